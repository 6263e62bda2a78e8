"""Internal helpers: input validation, parameter checks, random generators."""
