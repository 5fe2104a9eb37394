"""The studies: many runs of the simulator and the analysis answering one question each. The paper's
section 4 reproduced (`reproduction`: `mprc reproduce`), sweeps and Monte Carlo over configuration and
scenario fields (`sweeps`: `mprc sweep`) and every compensation method on the same plant and scenarios
(`comparison`: `mprc compare`)."""
