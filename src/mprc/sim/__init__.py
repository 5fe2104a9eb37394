"""The simulated servo: the C core's binding (`binding`), the C kernel's structs from a configuration and
the controller's parameters and a run of the kernel (`kernel`), a run on resolved schedules (`run`:
`mprc.simulate` resolves them), its result (`result`), the recording streamed to disk (`recording`),
the run's verdict (`verdict`), scenarios (`scenario`) and the plant on its own (`plant`)."""
