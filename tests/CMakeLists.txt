# CLI-level tests are added here.
