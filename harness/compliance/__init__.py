"""`cfsim check`, the FMI compliance gate: one module per group of checks, and the fixtures it swaps in
(their sources are package data in fixture_sources/)."""
