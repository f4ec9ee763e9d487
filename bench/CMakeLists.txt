# Benchmarks (built with PLANTNERF_BUILD_BENCH); see docs/performance.md.
