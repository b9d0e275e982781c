"""The model's domain in one place: the defaults and the bounds of every input a fit takes.

The app's input schemas, its forms and the engine's checks read these, so that an input
the service accepts is one the fit accepts too (issue 13, item 5). Sources: MODEL.md's
table of symbols and the thesis (tables 1 and 2, section 3).

A bound is a closed interval ``[low, high]`` in the unit its name ends with. The service's
bounds lie inside the engine's own checks (``engine.fit_problem``, ``engine.params``):
they are what a coach may enter, the engine's are what the model can compute.

This module imports nothing from the engine, so every engine module may import it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

# --- constants -------------------------------------------------------------------------------

#: Gravity g of the model [m/s²] (MODEL.md: 9.81): the scales T = √(L/g), V = √(gL).
GRAVITY_M_S2 = 9.81
#: Standard gravity [m/s²] (CGPM 1901, exact): the size of "1 g" in a phone's export.
STANDARD_GRAVITY_M_S2 = 9.80665

# --- defaults --------------------------------------------------------------------------------

#: Limb segment length L, thigh = shank [m] (thesis table 1).
LIMB_LENGTH_M = 0.48
#: Knee moment-arm ratio r/L [-] (thesis table 1; 0.05-0.12 across people).
MOMENT_ARM_RATIO = 0.075
#: Mass of the lower limbs over body mass M_a/BM [-] (MODEL.md: 0.20).
LIMB_MASS_FRACTION = 0.20
#: Inner knee angle at the start of a lift θ₀ [deg] (the thesis' protocol, figure 12).
KNEE_ANGLE_DEG = 70.0
#: Ramp angle of the machine γ [deg] (MIT Z Center machine: π/6).
RAMP_ANGLE_DEG = 30.0
#: Ramp angle of the machine γ [rad].
RAMP_ANGLE_RAD = math.pi / 6


@dataclass(frozen=True)
class Bound:
    """A closed interval ``[low, high]`` of an input, with its name and unit for messages."""

    low: float
    high: float
    what: str
    unit: str = ""

    def __contains__(self, value: object) -> bool:
        return isinstance(value, int | float) and self.low <= value <= self.high

    def describe(self) -> str:
        """'20-300 kg': the interval in words."""
        unit = f" {self.unit}" if self.unit else ""
        return f"{self.low:g}-{self.high:g}{unit}"


# --- the bounds of what a coach may enter (each inside the engine's own checks) ------------

#: Body mass BM [kg]; the fit checks 20-300 kg (engine.fit_problem).
BODY_MASS_KG = Bound(20.0, 300.0, "body mass", "kg")
#: Limb segment length L [m]: adults' thighs 0.35-0.6 m with margin; the fit checks 0.1-1.0 m.
LIMB_LENGTH_RANGE_M = Bound(0.2, 0.8, "thigh length", "m")
#: Knee moment-arm ratio r/L [-]: the thesis' 0.05-0.12 with margin; the fit checks (0, 0.5).
MOMENT_ARM_RATIO_RANGE = Bound(0.01, 0.3, "knee moment-arm ratio r/L")
#: Start knee angle θ₀ [deg]: the thesis' 70° protocol and the depths a leg press is used
#: at. Straighter starts leave too short a push to fit: at 150° the travel to lock-out,
#: 2L(1 - cos φ₀), is 3 cm and a rep lasts 50 ms, 5 samples at 100 Hz (the fit needs 8); at
#: 120° it is 13 cm. The engine checks [0, 180).
KNEE_ANGLE_RANGE_DEG = Bound(20.0, 120.0, "start knee angle", "°")
#: Ramp angle γ [deg]: horizontal sled (0°) to vertical stack (90°), the engine's range.
RAMP_ANGLE_RANGE_DEG = Bound(0.0, 90.0, "ramp angle", "°")
#: Moving mass of the chair or sled M_c [kg]; the engine checks ≥ 0.
CHAIR_MASS_KG = Bound(0.0, 1000.0, "chair mass", "kg")
#: Measured friction of the moving parts [N]; the engine checks ≥ 0.
FRICTION_N = Bound(0.0, 2000.0, "friction", "N")
#: Stack load M_w [kg] of one recording: more than any machine carries is refused outright.
LOAD_KG = Bound(0.0, 2000.0, "load", "kg")

# --- a load against the athlete ------------------------------------------------------------
# In the model's units a load is μ_w = M_w/M_a = M_w/(0.20 BM). The thesis' strength runs take
# μ* = 10-15 (figures 5, 6, 14), M* = 2-3 BM, and from the protocol's 70° such an athlete
# starts at most about μ_w = 19, 3.8 BM (MODEL.md's 1RM at the start angle, μ_T = 4, γ = 30°).

#: Above this many body masses a load is asked to be confirmed (μ_w = 25, beyond the
#: thesis' strongest athlete at 70°), unless the athlete's earlier results reach it.
SOFT_LOAD_PER_BODY_MASS = 5.0
#: Above this many times the athlete's best earlier result (the heaviest load recorded, the
#: highest M* or e1RM fitted) a load is asked to be confirmed: no one gains half their
#: strength between two test days.
SOFT_LOAD_PER_BEST_EARLIER = 1.5
#: Above this many body masses a load is refused (μ_w = 60, four times the strength of the
#: thesis' runs): a typing error, not a lift.
HARD_LOAD_PER_BODY_MASS = 12.0

#: A test day may be dated at most this many days after today (a coach east of the server).
TEST_DATE_AHEAD_DAYS = 1
