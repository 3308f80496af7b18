# Google Benchmark binaries, one per concept (issue 5).
