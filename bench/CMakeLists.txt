# Benchmarks (Google Benchmark or bench programs that print ratios against a baseline run side by
# side). One folder per stage.
add_subdirectory(spline)
add_subdirectory(tracking)
add_subdirectory(synthesis)
add_subdirectory(training)
add_subdirectory(python)
add_subdirectory(live)
add_subdirectory(accuracy)
