"""The parameter schema: every parameter of a deposit, declared once.

Standard library only: the YADE scripts (Debian's python3), the study table checker and the CLI
all import this module. Each parameter has a name, an SI unit, a default, a valid range and a help
text; ``resolve`` turns a partial mapping of values into the complete, checked set a run uses.

Coordinates used by every scene: x is the tube axis (horizontal), z points up, gravity acts along
-z, and the flue gas (and the particles) come from above, by default straight down (the back pass).
"""

import ast
import math
import tomllib
from dataclasses import dataclass

DEFAULT_RESTITUTION = 0.1


class ParamError(ValueError):
    """A parameter value or combination outside what the schema allows (one-line message)."""


@dataclass(frozen=True)
class Param:
    name: str
    kind: type
    unit: str
    default: object
    help: str
    group: str
    lo: float = None
    hi: float = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple = None

    def allowed(self):
        """Human-readable statement of the allowed values."""
        if self.choices:
            return "one of " + "|".join(str(c) for c in self.choices)
        if self.kind is bool:
            return "true or false"
        if self.lo is None and self.hi is None:
            return "any %s" % self.kind.__name__
        # an unbounded side is open: only finite numbers are taken
        left = "(" if self.lo_open or self.lo is None else "["
        right = ")" if self.hi_open or self.hi is None else "]"
        lo = "-inf" if self.lo is None else "%g" % self.lo
        hi = "inf" if self.hi is None else "%g" % self.hi
        return "%s in %s%s, %s%s" % (self.kind.__name__, left, lo, hi, right)


def _p(name, kind, unit, default, help, group, **limits):
    return Param(name, kind, unit, default, help, group, **limits)


_PARAMS = [
    # --- scene and run control ---
    _p("scene", str, "-", "tube", "target the particles are fed onto: a horizontal tube "
       "(axis along x) or a plate facing the flow", "scene", choices=("tube", "plate")),
    _p("n_particles", int, "-", 1000, "particles to deposit (the feed runs until this many rest "
       "on the target, or target_thickness is reached)", "scene", lo=1, hi=10_000_000),
    _p("target_thickness", float, "m", None, "stop feeding once the deposit is this thick: the "
       "mean height of its upper surface above the target over the central region (a plate "
       "less 3 d_max from its ends and edges, a tube's arc within 20 deg of the stagnation "
       "line; core/thickness.py); n_particles stays the cap; unset = feed n_particles",
       "scene", lo=0.0, hi=0.1, lo_open=True),
    _p("seed", int, "-", 1, "seed of the particle feed (sizes, positions); the same seed gives a "
       "byte-identical packing", "scene", lo=0, hi=2**31 - 1),
    _p("lean", bool, "-", True, "skip work the physics does not need: particles enter just before "
       "their first possible contact, rebounding/missing particles are removed as they leave; "
       "false = particles fed from the far inlet plane, every step of the flight integrated",
       "scene"),
    _p("freeze", bool, "-", False, "with lean: the active zone. A grain that has stayed in place "
       "and slow for a few checks is frozen (not integrated), and a frozen grain out of reach of "
       "every moving one leaves the simulation until one comes near, so a check costs what the "
       "moving grains cost, not what the deposit holds; false = every grain integrated to the end",
       "scene"),
    # --- particles ---
    _p("size_dist", str, "-", "uniform", "diameter distribution between d_min and d_max: uniform, "
       "or log-normal (median sqrt(d_min*d_max), spread d_log_sigma) truncated to [d_min, d_max]",
       "particles", choices=("uniform", "lognormal")),
    _p("d_min", float, "m", 30e-6, "smallest particle diameter", "particles",
       lo=1e-6, hi=1e-3),
    _p("d_max", float, "m", 60e-6, "largest particle diameter", "particles", lo=1e-6, hi=1e-3),
    _p("d_log_sigma", float, "-", 0.3, "standard deviation of ln(d) for size_dist=lognormal",
       "particles", lo=0.0, hi=2.0),
    _p("density", float, "kg/m^3", 2300.0, "particle density (fly ash 2000-2600)", "particles",
       lo=100.0, hi=20000.0),
    _p("young", float, "Pa", 7.0e10, "particle Young's modulus (real value; see stiffness_scale)",
       "particles", lo=1e5, hi=1e12),
    _p("poisson", float, "-", 0.25, "particle Poisson's ratio", "particles",
       lo=0.0, hi=0.5, hi_open=True),
    _p("friction", float, "-", 0.4, "Coulomb friction coefficient mu between particles",
       "particles", lo=0.0, hi=2.0),
    _p("restitution", float, "-", None, "normal coefficient of restitution e_n; default %g unless "
       "beta is given (give one of the two)" % DEFAULT_RESTITUTION, "particles",
       lo=0.0, hi=1.0, lo_open=True),
    _p("beta", float, "-", None, "model damping ratio beta of eta_n = 2 beta sqrt(m* k_n sqrt(delta)) "
       "(secant Hertz stiffness); instead of restitution", "particles", lo=0.0, hi=10.0),
    _p("surface_energy", float, "J/m^2", 1.0, "DMT adhesion surface energy gamma, pull-off force "
       "4 pi gamma R*; 0 = no adhesion (then almost nothing sticks to a tube: "
       "docs/deposition.md)", "particles", lo=0.0, hi=10.0),
    _p("rolling_resistance", float, "-", 0.2, "rolling-resistance coefficient (stands for the "
       "particles' irregular shape): the rolling moment is capped at this times R* |Fn|; "
       "0 = perfect spheres", "particles", lo=0.0, hi=1.0),
    _p("twisting_resistance", float, "-", 0.2, "twisting-resistance coefficient (shape, as "
       "rolling_resistance): the moment about the contact normal is capped at this times "
       "R* (|Fn| + F_ad); 0 = point contacts that spin freely (an adhesive pair then twirls "
       "round its contact for milliseconds: docs/deposition.md)", "particles", lo=0.0, hi=1.0),
    _p("stiffness_scale", float, "-", 1.0, "E_simulated / E_real applied to particles and target: "
       "<1 softens contacts for a larger time step, and changes capture and porosity "
       "(docs/performance.md)",
       "particles", lo=1e-4, hi=1.0, lo_open=False),
    # --- target ---
    _p("target_young", float, "Pa", 2.0e11, "Young's modulus of the tube/plate (steel)", "target",
       lo=1e5, hi=1e13),
    _p("target_poisson", float, "-", 0.3, "Poisson's ratio of the tube/plate (steel)", "target",
       lo=0.0, hi=0.5, hi_open=True),
    _p("target_friction", float, "-", 0.4, "friction coefficient particle-target", "target",
       lo=0.0, hi=2.0),
    _p("tube_diameter", float, "m", 4e-3, "outer diameter of the tube (scaled down from boiler "
       "tubes so a deposit forms from thousands, not millions, of particles)", "target",
       lo=1e-4, hi=0.2),
    _p("tube_surface", str, "-", "cylinder", "the tube's surface: a smooth cylinder (one contact "
       "per particle, R* = r R/(r + R) with R the tube radius) or facets (a polygon of "
       "two-triangle rectangles, as a mesh-based code sees it: a particle on a rectangle's "
       "diagonal or a ridge has two contacts; docs/deposition.md)", "target",
       choices=("cylinder", "facets")),
    _p("section_length", float, "m", 0.5e-3, "length of the tube section / plate along x (the tube "
       "axis); particles are fed over this length", "target", lo=1e-5, hi=0.1),
    _p("plate_width", float, "m", 4e-3, "width of the plate across the flow (along y)", "target",
       lo=1e-5, hi=0.2),
    # --- flow ---
    _p("inlet_speed", float, "m/s", 2.0, "particle speed at the inlet, i.e. the impact speed "
       "(the gas runs at 5-15 m/s; particles decelerate towards the stagnation point, and above "
       "~5 m/s almost none stick: docs/deposition.md)", "flow", lo=0.0, hi=200.0, lo_open=True),
    _p("inlet_angle_deg", float, "deg", 0.0, "angle of the flow from straight down, tilted towards "
       "+y (0 = flow along gravity, 90 = horizontal cross-flow)", "flow", lo=0.0, hi=90.0),
    _p("gravity", float, "m/s^2", 9.81, "gravitational acceleration, along -z", "flow",
       lo=0.0, hi=1000.0),
    _p("feed_rate", float, "1/s", 5.0e6, "particles entering per second of simulated time, spread "
       "uniformly over the inlet (with lean, also sooner: as soon as the last impact is over, "
       "and with feed_after_landing never before the last one fed has landed); "
       "scene.json gives the stream's solid fraction it stands for, well above a few per cent "
       "not a dilute flow (0.53 on a 0.5 mm plate at the defaults: docs/performance.md)",
       "flow", lo=1.0, hi=1e9),
    _p("feed_after_landing", bool, "-", True, "with lean: the next particle enters only once the "
       "last one fed has touched something or left the domain, as in a dilute flow; false = it "
       "may enter while the last one still flies, behind it (trains of fliers, each too close "
       "to the next to be moved along its parabola: docs/deposition.md)", "flow"),
    # --- numerics and stop ---
    _p("dt_fraction", float, "-", 0.2, "time step as a fraction of the P-wave step "
       "r_min / sqrt(E_sim / rho) of the smallest particle", "numerics",
       lo=0.0, hi=1.0, lo_open=True, hi_open=True),
    _p("check_contact_times", float, "-", 2.0, "a Python check (feed, removal, rest test, the "
       "rolling and twisting caps) follows at most this many Hertz contact times of a mean pair "
       "at the inlet speed (also at most one feed interval and the flight over r_min); the caps "
       "act only at checks, so the deposit depends on it (docs/performance.md)",
       "numerics", lo=0.0, hi=100.0, lo_open=True),
    _p("rest_ke_fraction", float, "-", 1e-4, "rest criterion: the deposit is at rest when the mean "
       "translational kinetic energy per particle is below this fraction of a mean particle's "
       "inlet kinetic energy (1e-4: mean speed ~1% of the inlet speed)",
       "numerics", lo=0.0, hi=1.0, lo_open=True),
    _p("max_sim_time", float, "s", 1.0, "simulated time limit (the run stops and says so)",
       "numerics", lo=0.0, lo_open=True),
    _p("max_feed_factor", float, "-", 50.0, "feed limit: stop (stop_reason feed_limit) once this "
       "many times n_particles have been fed, when the target captures too little",
       "numerics", lo=1.0, hi=1e6),
    _p("max_wall_time", float, "s", 3600.0, "wall-clock limit (the run stops and says so)",
       "numerics", lo=0.0, lo_open=True),
    _p("vtk", bool, "-", True, "write deposit.vtk (spheres) and target.vtk for ParaView", "output"),
]

PARAMS = {p.name: p for p in _PARAMS}


def defaults():
    """Mapping of every parameter name to its declared default (None = unset)."""
    return {p.name: p.default for p in _PARAMS}


def _coerce(param, value):
    if param.kind is bool:
        if isinstance(value, bool):
            return value
        if isinstance(value, str) and value.lower() in ("true", "false", "1", "0", "yes", "no"):
            return value.lower() in ("true", "1", "yes")
        if isinstance(value, int) and value in (0, 1):
            return bool(value)
        raise ParamError("%s=%r: allowed %s" % (param.name, value, param.allowed()))
    if param.kind is int:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or value != int(value):
            raise ParamError("%s=%r: allowed %s" % (param.name, value, param.allowed()))
        return int(value)
    if param.kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParamError("%s=%r: allowed %s" % (param.name, value, param.allowed()))
        return float(value)
    if not isinstance(value, str):
        raise ParamError("%s=%r: allowed %s" % (param.name, value, param.allowed()))
    return value


def check_value(name, value, table=None):
    """Return ``value`` coerced to the parameter's type, or raise ParamError naming the range.

    ``table`` is the parameter table (default PARAMS, the deposit's; CONTACT_PARAMS for impacts).
    """
    table = PARAMS if table is None else table
    if name not in table:
        hint = ("fouling params lists them all" if table is PARAMS
                else "allowed: " + ", ".join(table))
        raise ParamError("unknown parameter %r (%s)" % (name, hint))
    param = table[name]
    if value is None:
        if param.default is None:
            return None
        raise ParamError("%s: a value is required, allowed %s" % (name, param.allowed()))
    value = _coerce(param, value)
    if param.choices and value not in param.choices:
        raise ParamError("%s=%r: allowed %s" % (name, value, param.allowed()))
    if param.kind in (int, float):
        if not math.isfinite(value):
            raise ParamError("%s=%r: allowed %s" % (name, value, param.allowed()))
        below = param.lo is not None and (value < param.lo or (param.lo_open and value == param.lo))
        above = param.hi is not None and (value > param.hi or (param.hi_open and value == param.hi))
        if below or above:
            raise ParamError("%s=%g %s: allowed %s" % (name, value, param.unit, param.allowed()))
    return value


def parse_value(name, text, table=None):
    """Parse a command-line or table value (text) for parameter ``name``.

    Numbers and quoted strings are read as Python literals (as yade-batch tables do); a bare word
    is taken as a string, so ``scene=tube`` and ``scene='tube'`` both work.
    """
    text = text.strip()
    try:
        value = ast.literal_eval(text)
    except (ValueError, SyntaxError):
        value = text
    return check_value(name, value, table)


def parse_assignment(text, table=None):
    """Split ``NAME=VALUE`` and parse the value; return (name, value)."""
    if "=" not in text:
        raise ParamError("%r: expected NAME=VALUE" % text)
    name, raw = text.split("=", 1)
    name = name.strip()
    return name, parse_value(name, raw, table)


def parse_assignments(texts, table=None):
    """Parse ``NAME=VALUE`` strings (repeated --set options) into a dict of checked values.

    A name given twice is refused (ParamError), not silently taken from its last assignment.
    """
    values = {}
    for text in texts:
        name, value = parse_assignment(text, table)
        if name in values:
            raise ParamError("%s is set twice (%r and %r): set each parameter once"
                             % (name, values[name], value))
        values[name] = value
    return values


def load_params_file(path):
    """Read a TOML parameter file: flat ``name = value`` pairs of deposit parameters.

    Parameters
    ----------
    path : str
        The file, as the user gave it (messages name it so).

    Returns
    -------
    dict
        The file's parameters, each checked and typed by ``check_value`` (as ``--set`` values
        are), in the file's order; not completed (``resolve`` does that, after overrides).

    Raises
    ------
    ParamError
        One line starting with ``path``: the file cannot be read, is not TOML (the decoder's
        message names the line), holds a table or an array, an unknown name or a value outside
        what the parameter allows. A name given twice is a TOML error.
    """
    if not path:
        raise ParamError("--params needs the path of a TOML file of name = value pairs")
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except OSError as exc:
        raise ParamError("cannot read parameter file %s: %s" % (path, exc.strerror or exc)) \
            from None
    except UnicodeDecodeError:
        raise ParamError("parameter file %s is not UTF-8 text, as TOML must be" % path) from None
    except tomllib.TOMLDecodeError as exc:
        raise ParamError("parameter file %s is not valid TOML: %s" % (path, exc)) from None
    values = {}
    for name, value in data.items():
        if isinstance(value, (dict, list)):
            what = "a table" if isinstance(value, dict) else "an array"
            allowed = ("allowed " + PARAMS[name].allowed() if name in PARAMS else
                       "allowed flat name = value pairs, no tables (fouling params lists the "
                       "names)")
            raise ParamError("%s: %s is %s: %s" % (path, name, what, allowed))
        try:
            values[name] = check_value(name, value)
        except ParamError as exc:
            raise ParamError("%s: %s" % (path, exc)) from None
    return values


def resolve(values=None):
    """Complete and check a parameter set.

    Parameters
    ----------
    values : mapping of str to object, optional
        Parameters that differ from the defaults. Unknown names are refused.

    Returns
    -------
    dict
        Every parameter, checked, with cross-parameter rules applied: ``restitution`` gets its
        default only when ``beta`` is not given.

    Raises
    ------
    ParamError
        With a one-line message naming the parameter and what is allowed.
    """
    given = dict(values or {})
    out = defaults()
    for name, value in given.items():
        out[name] = check_value(name, value)
    if out["d_min"] > out["d_max"]:
        raise ParamError("d_min=%g m > d_max=%g m: d_min must not exceed d_max"
                         % (out["d_min"], out["d_max"]))
    if out["restitution"] is not None and out["beta"] is not None:
        raise ParamError("restitution and beta are both given: give one of the two damping forms")
    if out["restitution"] is None and out["beta"] is None:
        out["restitution"] = DEFAULT_RESTITUTION
    return out


def describe():
    """Text table of every parameter: name, unit, default, allowed values, help."""
    lines = []
    group = None
    for p in _PARAMS:
        if p.group != group:
            group = p.group
            lines.append("")
            lines.append("[%s]" % group)
        if p.default is None and p.name == "restitution":
            default = "%g if beta unset" % DEFAULT_RESTITUTION
        else:
            default = "unset" if p.default is None else str(p.default)
        lines.append("  %-19s %-7s default %-16s %s" % (p.name, p.unit, default, p.allowed()))
        lines.append("      %s" % p.help)
    return "\n".join(lines).lstrip("\n")


# --- contact benchmarks: two-body impacts (yade_scripts/impact.py, validation/) ---
# A contact case names the two bodies and the impact; its material, damping, friction and time
# step parameters become a full deposit parameter set (``contact_deposit_params``), so the impact
# runs exactly the physics the deposits run. Body 1 is a sphere moving towards body 2 (a second
# sphere, an infinite wall or a large facet); the incidence plane is x-z, z along the normal.

CONTACT_CASES = ("sphere-sphere", "sphere-wall", "sphere-facet", "sphere-tube")
# The sphere-tube case's default tube radius, in sphere radii: the studies' 1 mm tube and a
# 50 um particle.
TUBE_RADII = 10.0

_CONTACT_PARAMS = [
    _p("case", str, "-", "sphere-wall", "the two bodies: sphere-sphere, sphere-wall (utils.wall, "
       "an infinite plane), sphere-facet (one large triangle) or sphere-tube (the deposits' "
       "smooth tube, axis along y: the impact is 2-D in x-z)", "contact", choices=CONTACT_CASES),
    _p("radius", float, "m", 25e-6, "radius of sphere 1 (the impacting sphere)", "contact",
       lo=1e-7, hi=1.0),
    _p("radius2", float, "m", None, "radius of sphere 2 (sphere-sphere; default: radius) or of "
       "the tube (sphere-tube; default: %g x radius)" % TUBE_RADII, "contact", lo=1e-7, hi=1.0),
    _p("young", float, "Pa", PARAMS["young"].default, "Young's modulus of the spheres", "contact",
       lo=PARAMS["young"].lo, hi=PARAMS["young"].hi),
    _p("poisson", float, "-", PARAMS["poisson"].default, "Poisson's ratio of the spheres",
       "contact", lo=0.0, hi=0.5, hi_open=True),
    _p("density", float, "kg/m^3", PARAMS["density"].default, "density of the spheres",
       "contact", lo=PARAMS["density"].lo, hi=PARAMS["density"].hi),
    _p("wall_young", float, "Pa", PARAMS["target_young"].default, "Young's modulus of the wall "
       "or facet (steel)", "contact", lo=PARAMS["target_young"].lo, hi=PARAMS["target_young"].hi),
    _p("wall_poisson", float, "-", PARAMS["target_poisson"].default, "Poisson's ratio of the "
       "wall or facet", "contact", lo=0.0, hi=0.5, hi_open=True),
    _p("speed", float, "m/s", 10.0, "impact speed: magnitude of the relative velocity of the two "
       "bodies before contact", "contact", lo=0.0, hi=200.0, lo_open=True),
    _p("angle_deg", float, "deg", 0.0, "incident angle between the relative velocity and the "
       "contact normal (0 = normal impact)", "contact", lo=0.0, hi=89.0),
    _p("spin", float, "rad/s", 0.0, "initial angular velocity of sphere 1 about y (the normal "
       "of the incidence plane, right-handed); positive spin moves its lowest point towards -x",
       "contact", lo=-1e9, hi=1e9),
    _p("restitution", float, "-", None, "normal restitution coefficient e_n; default 1 (elastic) "
       "unless beta is given (give one of the two)", "contact", lo=0.0, hi=1.0, lo_open=True),
    _p("beta", float, "-", None, PARAMS["beta"].help, "contact", lo=0.0, hi=10.0),
    _p("friction", float, "-", PARAMS["friction"].default, "Coulomb friction coefficient of the "
       "pair", "contact", lo=0.0, hi=2.0),
    _p("surface_energy", float, "J/m^2", 0.0, "DMT adhesion surface energy gamma of the pair "
       "(0 = none; the deposits' default is %g)" % PARAMS["surface_energy"].default, "contact",
       lo=0.0, hi=10.0),
    _p("dt_fraction", float, "-", PARAMS["dt_fraction"].default, PARAMS["dt_fraction"].help,
       "contact", lo=0.0, hi=1.0, lo_open=True, hi_open=True),
]

CONTACT_PARAMS = {p.name: p for p in _CONTACT_PARAMS}


def resolve_contact(values=None):
    """Complete and check a contact case (like ``resolve`` for deposits).

    Parameters
    ----------
    values : mapping of str to object, optional
        Contact parameters that differ from the defaults (CONTACT_PARAMS names).

    Returns
    -------
    dict
        Every contact parameter, checked; ``radius2`` defaults to ``radius`` (the tube's to
        TUBE_RADII x ``radius``); with neither
        ``restitution`` nor ``beta`` given the impact is elastic (``beta`` = 0).

    Raises
    ------
    ParamError
        With a one-line message naming the parameter and what is allowed.
    """
    out = {p.name: p.default for p in _CONTACT_PARAMS}
    for name, value in dict(values or {}).items():
        out[name] = check_value(name, value, CONTACT_PARAMS)
    if out["restitution"] is not None and out["beta"] is not None:
        raise ParamError("restitution and beta are both given: give one of the two damping forms")
    if out["restitution"] is None and out["beta"] is None:
        out["beta"] = 0.0
    if out["radius2"] is None:
        out["radius2"] = out["radius"] * (TUBE_RADII if out["case"] == "sphere-tube" else 1.0)
    elif out["case"] not in ("sphere-sphere", "sphere-tube") and out["radius2"] != out["radius"]:
        raise ParamError("radius2 is for case=sphere-sphere or sphere-tube only (case=%s)"
                         % out["case"])
    return out


def contact_deposit_params(contact):
    """The full deposit parameter set that gives a contact case's physics.

    The particle material, friction, adhesion, damping and time-step fraction come from the
    case; the wall/facet takes the target's place. Rolling resistance is off: the contact cases
    validate Hertz-Mindlin with slip and adhesion, not the rolling moment. Sizes and feed are
    irrelevant to two-body physics and keep their defaults (the impact scene passes its radii to
    the physics builder directly).
    """
    return resolve({
        "young": contact["young"], "poisson": contact["poisson"], "density": contact["density"],
        "friction": contact["friction"], "target_friction": contact["friction"],
        "target_young": contact["wall_young"], "target_poisson": contact["wall_poisson"],
        "restitution": contact["restitution"], "beta": contact["beta"],
        "surface_energy": contact["surface_energy"], "rolling_resistance": 0.0,
        "twisting_resistance": 0.0,
        "dt_fraction": contact["dt_fraction"]})
