# bench/tracking
