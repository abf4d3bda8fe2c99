# bench/tracking: stereo frames per second from video decode through triangulation, against decode
# alone and an OpenCV SimpleBlobDetector + cv::triangulatePoints baseline. Run:
#   build/<dir>/bench/tracking/tracking_bench [--frames 240 --width 640 --height 480 --markers 30]
add_executable(tracking_bench tracking_bench.cc)
target_link_libraries(tracking_bench PRIVATE labial_tracking labial::opencv Eigen3::Eigen)
labial_set_warnings(tracking_bench)
