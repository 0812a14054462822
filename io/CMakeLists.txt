# io: the command line (and, with the DDS work, plant I/O and telemetry).
