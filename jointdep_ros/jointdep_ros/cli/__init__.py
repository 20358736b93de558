"""The `jointdep` command: one module per verb, dispatched by `main`."""
