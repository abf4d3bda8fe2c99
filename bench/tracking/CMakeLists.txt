# bench/tracking: CPU per stereo frame from decoding through triangulation, against decoding
# alone and an OpenCV SimpleBlobDetector + cv::triangulatePoints baseline, with issue 19's goals.
# Run:
#   build/<dir>/bench/tracking/tracking_bench [--frames 120 --width 640 --height 480 --markers 30]
#     [--repeat 3 --decoder-threads 0 --read-ahead 4]
#     [--recording ffv1-yuv420p,opencv-mjpg,png] (the default; also ffv1-yuv420p-range,
#     ffv1-bgr0, ffv1-gray, opencv-ffv1)
add_executable(tracking_bench tracking_bench.cc)
target_link_libraries(tracking_bench PRIVATE labial_tracking labial::opencv Eigen3::Eigen fmt::fmt)
labial_set_warnings(tracking_bench)

# The simulator's corpus through `labial capture` against its ground truth (issue 7's demo
# figures). Run: build/<dir>/bench/tracking/simulated_capture_bench --preset demo --seed 1
add_executable(simulated_capture_bench simulated_capture_bench.cc)
target_link_libraries(simulated_capture_bench PRIVATE labial_tracking labial_params
  labial_simulator)
labial_set_warnings(simulated_capture_bench)
