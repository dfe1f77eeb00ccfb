"""The benchmark: the pipeline's stage times and memory over synthetic assemblies of
growing size, beside a naive baseline, against the project's targets (``archimedes bench``)."""
