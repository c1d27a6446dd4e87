"""Physics validation suites, one module per solver (``nanorheo validate srd | srd-colloid |
fem``); the Check record and the runner live in :mod:`nanorheo.validate.checks`."""
