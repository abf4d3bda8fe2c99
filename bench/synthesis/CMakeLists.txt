# bench/synthesis
