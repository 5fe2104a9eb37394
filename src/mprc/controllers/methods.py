"""The registry of the compensation methods: one `Method` record per method, which every command, the
simulator, the comparison, the export and the cost read (`method`, `names`)."""

from __future__ import annotations

from dataclasses import dataclass

from mprc.errors import InputError

__all__ = [
    "Method",
    "REGISTRY",
    "METHODS",
    "CONTROLLERS",
    "ALIASES",
    "PARTS",
    "CHECKS",
    "COMMANDS",
    "method",
    "names",
    "help_text",
    "canonical_controller",
]

#: the compensations a method runs beside the PI cascade, and the loops each switches on:
#: ``bank`` the resonator bank (both loops), ``eso`` the disturbance observer's compensation of iq_ref,
#: ``rc`` the repetitive controllers and ``ff`` the feedforward table (the speed loop)
PARTS = {"bank": ("current", "speed"), "eso": ("speed",), "rc": ("speed",), "ff": ("speed",)}
#: the check before a run, a design or an export of each part (the analysis layer maps each key to its
#: function): ``envelope`` the frozen-frequency stability scan of the bank's loop over the envelope,
#: ``eso_loop`` the observer's loop (stability, its poles, the phase margin), ``rc_condition`` the
#: repetitive controllers' plug-in condition; the feedforward table is open loop (none)
CHECKS = {"bank": "envelope", "eso": "eso_loop", "rc": "rc_condition"}
#: the commands a method can be offered by
COMMANDS = ("simulate", "compare", "design", "export-c")


@dataclass(frozen=True)
class Method:
    """One compensation method.

    Attributes
    ----------
    name : str - its name (``--controller``, ``--methods``, ``Scenario.method``)
    description : str - what it is, in a line (the help, `mprc compare`'s tables)
    parts : tuple of str - the compensations it runs beside the PI cascade (`PARTS`): its parameters from
        the configuration (`mprc.controllers.from_config.controller_params`) and its state (`state_bytes`)
        are those of its parts; none: the PI cascade alone
    commands : tuple of str - the commands that offer it (`COMMANDS`)
    aliases : tuple of str - its other names
    phase : str - the bank's phase-shift angles: ``scheduled`` (the bank's schedules) or ``zero`` (theta = 0
        at every speed: resonators without phase shift)
    runs_as : str or None - the method the simulator runs for it (on the configuration `mprc compare` gives
        it), when not its own
    compensates_with : str - what it compensates with, in words (the exported header's note without the bank)
    eso_harmonics : str or None - the observer's resonant terms (``eso.harmonics``) on the configuration
        `mprc compare` gives it: ``none`` without any, ``bank`` the configured ones or, when none are, the
        bank's; None: as configured
    """

    name: str
    description: str
    parts: tuple[str, ...]
    commands: tuple[str, ...] = COMMANDS
    aliases: tuple[str, ...] = ()
    phase: str = "scheduled"
    runs_as: str | None = None
    compensates_with: str = ""
    eso_harmonics: str | None = None

    @property
    def compensates(self) -> bool:
        """It runs a compensation beside the PI cascade (any `parts`); the PI cascade alone runs none."""
        return bool(self.parts)

    @property
    def uses_bank(self) -> bool:
        """It runs the resonator bank: the bank's rows, their schedules and the envelope check."""
        return "bank" in self.parts

    @property
    def designs_schedules(self) -> bool:
        """Its bank runs designed phase schedules (`phase` ``scheduled``): what `mprc design`'s
        --model, --segments and --save-schedules design and write."""
        return self.uses_bank and self.phase == "scheduled"

    @property
    def loops(self) -> tuple[str, ...]:
        """The loops whose compensation its switch-on times switch on (``current``, ``speed``)."""
        return tuple(loop for loop in ("current", "speed") if any(loop in PARTS[p] for p in self.parts))

    @property
    def reads_angle(self) -> bool:
        """Its servo reads the measured gimbal angle (``mprc_servo_set_angle`` every speed task): the
        repetitive controllers' mechanical table and the feedforward table."""
        return "rc" in self.parts or "ff" in self.parts

    @property
    def checks(self) -> tuple[str, ...]:
        """The keys of its checks (`CHECKS`), one per part that has one."""
        return tuple(CHECKS[p] for p in self.parts if p in CHECKS)

    @property
    def simulated(self) -> str:
        """The simulator's method for it: `runs_as`, else its own name."""
        return self.runs_as or self.name

    def state_bytes(self, cfg, precision: str = "double") -> int:
        """Its own controller state and tables on ``cfg`` in bytes (beyond the PI cascade's), from the
        C sizes of the installed core of ``precision`` (`mprc.core_tables`), the sum over its `parts`:
        the bank's resonators (two per current row: d and q) and their rows; the RC's tables and
        structs; the ESO's struct and parameters; the feedforward table and its two ints."""
        from mprc.config.bank import bank
        from mprc.controllers.from_config import rc_defs
        from mprc.core_tables import tables

        t = tables(precision)
        parts = {
            "bank": lambda: sum(
                (2 if d.loop == "current" else 1) * t.size("mprc_resonator") + t.size("mprc_resonator_def")
                for d in bank(cfg)
            ),
            "rc": lambda: sum(
                t.size("mprc_rc") + t.size("mprc_rc_def") + d.n_bins * t.real_size for d in rc_defs(cfg)
            ),
            # the struct holds MPRC_ESO_HARMONICS_MAX harmonics whatever is used
            "eso": lambda: t.size("mprc_eso") + t.size("mprc_eso_params"),
            "ff": lambda: len(cfg["ff.table_A"]) * t.real_size + 2 * 4,
        }
        return sum(parts[p]() for p in self.parts)


#: every method, in the order of the tables
REGISTRY: dict[str, Method] = {
    m.name: m
    for m in (
        Method(
            "pi", "the PI cascade alone (the reference of every suppression)", (), ("simulate", "compare")
        ),
        Method("mprc", "phase-shift resonators in both loops (the bank, eqs. 14 and 24)", ("bank",)),
        Method(
            "pr",
            "proportional-resonant control: the bank's resonators without phase shift (theta = 0 at every "
            "speed)",
            ("bank",),
            phase="zero",
        ),
        Method(
            "rc",
            "angle-domain plug-in repetitive control in the speed loop (rc.*)",
            ("rc",),
            compensates_with="repetitive controllers",
        ),
        Method(
            "eso",
            "extended state observer of the lumped disturbance compensating iq_ref (eso.*; mprc compare "
            "runs it without resonant terms)",
            ("eso",),
            compensates_with="disturbance observer",
            eso_harmonics="none",
        ),
        Method(
            "eso+res",
            "the ESO with resonant terms at the bank's speed-loop frequencies (60 omega and Omega for the "
            "paper's bank; eso.harmonics = bank, or the configured harmonics)",
            ("eso",),
            ("compare",),
            runs_as="eso",
            compensates_with="disturbance observer",
            eso_harmonics="bank",
        ),
        Method(
            "ff",
            "calibrated anticogging feedforward table beside the PI cascade (ff.table_A: mprc calibrate; "
            "mprc compare calibrates one by its default move when the configuration has none)",
            ("ff",),
            ("simulate", "compare", "export-c"),
            aliases=("ff+pi",),
            compensates_with="feedforward table",
        ),
        Method(
            "ff+mprc",
            "the feedforward table and the resonators",
            ("ff", "bank"),
            ("simulate", "compare", "export-c"),
        ),
    )
}
#: other names of a method: ``ff+pi`` is ``ff``, the table beside the PI cascade that every method keeps
ALIASES = {alias: m.name for m in REGISTRY.values() for alias in m.aliases}
#: the methods a Scenario runs (`mprc.sim.scenario.Scenario.method`), `mprc simulate --controller` offers
CONTROLLERS = tuple(m.name for m in REGISTRY.values() if m.runs_as is None)
#: the methods that compensate: every controller but the PI cascade alone
METHODS = tuple(name for name in CONTROLLERS if REGISTRY[name].compensates)


def names(command: str) -> tuple[str, ...]:
    """The methods ``command`` (one of `COMMANDS`) offers, in the registry's order."""
    return tuple(m.name for m in REGISTRY.values() if command in m.commands)


def help_text(command: str) -> str:
    """The methods ``command`` offers, each with its aliases and its description, for its --help."""
    return "; ".join(
        f"{m.name}{''.join(f' (or {a})' for a in m.aliases)}: {m.description}"
        for m in map(REGISTRY.get, names(command))
    )


def canonical_controller(name: str) -> str:
    """``name`` with an alias (`ALIASES`) replaced by the method it names."""
    return ALIASES.get(name, name)


def method(name, field: str = "method", allowed: tuple[str, ...] | None = None) -> Method:
    """The record of the method ``name`` (or of its alias); InputError naming ``field`` and the methods
    ``allowed`` (default every registered one) when it is none of them."""
    allowed = tuple(REGISTRY) if allowed is None else allowed
    key = canonical_controller(name) if isinstance(name, str) else name
    if key not in allowed:
        raise InputError(f"{field} = {name!r} is invalid: expected one of {', '.join(allowed)}")
    return REGISTRY[key]
