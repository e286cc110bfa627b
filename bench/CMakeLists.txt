# Benchmark programs (built with COMPAGE_BUILD_BENCHMARKS); see docs/benchmarks.md
