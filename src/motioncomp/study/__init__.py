"""The paper's study: presets, the planned stages and their cache, one module per experiment, the report."""
