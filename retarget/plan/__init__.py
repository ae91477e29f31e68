"""The plan: options and their validation, the pipeline, the phased result."""
