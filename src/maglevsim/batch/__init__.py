"""Many runs: the runner (points serially, in a process pool or on Dask, with checkpoints),
speed sweeps, Monte Carlo over rough profiles, sweeps of single passages."""
