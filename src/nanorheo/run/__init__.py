"""One run from a validated input: build, resume, run with its health checks, write results
(``nanorheo run``)."""
