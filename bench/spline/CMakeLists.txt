# bench/spline
