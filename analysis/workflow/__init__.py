"""The study workflow's plumbing: config, plan, run jobs, logs."""
