"""The benchmarks behind `mlmove bench ...`: each returns a dict that the command line prints
as JSON (world: map and simulator; agents: agent stack, data generation, trace hashes;
inference: the learned model; serve: the service under a live session)."""
