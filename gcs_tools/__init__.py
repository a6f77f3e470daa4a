"""Ground-side tools: `gcs sim`, `gcs fly`, `gcs reproduce` and friends (see `gcs --help`)."""
