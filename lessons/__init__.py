"""rayviz lessons: one TOML file per slide sequence, plus their loader and runner."""
