"""The controllers' parameters, below both the simulator and the analysis: the methods (`methods`),
the parameter structs that mirror the C core's (`params`), their values from a configuration
(`from_config`), which schedule each resonator runs (`schedule_choice`) and the PI loop's steady state
at a constant speed (`steady_state`)."""
