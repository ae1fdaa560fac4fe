"""Co-simulation: the one tick schedule (loop), its FMI and in-process backends, the interface contract
derived from the FMUs' io tables, mappings, SSP, setpoints and recording. Imports nothing from validation or
compliance."""
