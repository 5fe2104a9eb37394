"""The simulated servo: the C core's binding (`binding`), the servo's parameters for the kernel
(`kernel`), a run (`run`: `mprc.simulate`), its result (`result`), the recording streamed to disk
(`recording`), the run's verdict (`verdict`), scenarios
(`scenario`), the plant on its own (`plant`) and the controllers' pure-Python twin (`twin`), the
oracle the C is tested against."""
