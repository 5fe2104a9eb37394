"""The reference implementation of the C controllers in pure Python, one module per controller: the PI
(`pi`), the resonator and its schedule table (`resonator`), the extended state observer (`eso`), the
repetitive controller and the angle tables it shares with the feedforward (`rc`), the servo that
composes them with the bank and the feedforward table (`servo`), and the sin, cos, exp and expm1 they
all compute with (`trig`).

Each class does the arithmetic of its C counterpart in the same order (in double), so the double
build of the C core must agree with it to the last bit or nearly: the oracle the C core is tested
against; see ``core/control/include/mprc/*.h`` for the continuous forms and the difference equations.
"""
