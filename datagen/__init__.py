"""Data-generation tools the suites' generated data were made with (not plugins): trainers of the
controllers a suite ships, e.g. the antmaze suite's ant expert (`harness data expert ant`)."""
