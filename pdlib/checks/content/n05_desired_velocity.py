"""The checks of ``exercises/05_desired_velocity_exercises.ipynb``.

The notebook is on the desired velocity: where the particle rests, and the PD force.

Its exercises and checked questions, in the notebook's order, registered in
:mod:`pdlib.checks.registry` when this module is imported.
"""

from __future__ import annotations

from ... import model
from ..engine import Exercise, Mistake, case
from ..questions import Hint, Question
from ..registry import register

#: The exercise notebook these checks belong to (its stem).
NOTEBOOK = "05_desired_velocity_exercises"


rest_with_desired_velocity = register(
    Question(
        "rest_with_desired_velocity",
        "choice",
        NOTEBOOK,
        options=("a", "b", "c", "d"),
        key="fdb0784d8228dd251523b65467fa392c2749fae7508ab3920a35ca1be743c89d",
        feedback={
            "57b640c39ae7180412f5149fab9316c4ca09ddbd96cfac9ad22695aa86944105":
                "b v_d / m is the paper's typo: check the units, it is an acceleration (m/s^2), "
                "not a length. At rest the spring force k (x - x_d) balances b v_d, so the offset "
                "is b v_d / k.",
            "870711cac4dffb58c4ca86848d46952ccaffd39f017406d872ed61b3f125039a":
                "That is Misconception III: the desired-velocity term does not leave the target "
                "alone. At rest the damper still pushes with b (0 - v_d), and the spring must "
                "balance that push away from x_d.",
            "eb82270a266c913c036fd60a2f9ec425930ecae9747ca5bf0798184ced3e1565":
                "That is Misconception III: v_d is not an end velocity. A spring anchored at x_d "
                "cannot let the particle move away for ever, and with a spring the particle comes "
                "to rest; v_d only shifts where.",
        },
    )
)


def _ref_steady_state(m, k, b, x_d, v_d):
    return float(model.steady_state(m, k, b, x_d, v_d))


def _cases_steady_state(rng):
    out = [
        case(m=3.0, k=2.0, b=5.0, x_d=-1.0, v_d=1.5),
        case(m=1.0, k=4.0, b=4.0, x_d=0.0, v_d=-1.5),
        case(m=2.0, k=8.0, b=1.0, x_d=0.5, v_d=0.0),
    ]
    for _ in range(10):
        out.append(
            case(
                m=float(rng.uniform(0.2, 5)),
                k=float(rng.uniform(0.5, 50)),
                b=float(rng.uniform(0.1, 20)),
                x_d=float(rng.uniform(-2, 2)),
                v_d=float(rng.uniform(-3, 3)),
            )
        )
    return out


steady_state = register(
    Exercise(
        "steady_state",
        ("m", "k", "b", "x_d", "v_d"),
        _ref_steady_state,
        _cases_steady_state,
        "float",
        notebook=NOTEBOOK,
        forbidden=("pdlib.model.steady_state",),
        answer="the resting position (in m)",
        mistakes=[
            Mistake(
                "paper's typo b/m",
                lambda m, k, b, x_d, v_d: x_d + b * v_d / m,
                "your answer is x_d + (b/m) v_d: that is the paper's typo; check the units. "
                "b v_d / m is an acceleration, not a length; at rest the spring force k (x - x_d) "
                "balances b v_d, so the offset is (b/k) v_d.",
            ),
            Mistake(
                "ignores v_d",
                lambda m, k, b, x_d, v_d: x_d,
                "you returned x_d, as if the desired-velocity term had no effect. At rest x' = 0, "
                "so the damper still pushes with b (0 - v_d): the resting point moves by (b/k) v_d "
                "(Misconception III).",
            ),
            Mistake(
                "sign",
                lambda m, k, b, x_d, v_d: x_d - b * v_d / k,
                "the offset has the wrong sign. At rest -b v_d + k (x - x_d) = 0, so x = x_d + "
                "(b/k) v_d: the particle rests ahead of the target, in the direction of v_d.",
            ),
            Mistake(
                "final velocity",
                lambda m, k, b, x_d, v_d: v_d,
                "you returned v_d, but the question is where the particle rests. v_d is not its "
                "final velocity (that is 0); it only shifts the resting position.",
            ),
            Mistake(
                "floor division",
                lambda m, k, b, x_d, v_d: x_d + b * v_d // k,
                "// is floor division: it rounds the quotient down to a whole number "
                "(7.5 // 2 is 3.0, -0.5 // 2 is -1.0). The offset is the true quotient: "
                "x_d + b * v_d / k.",
            ),
        ],
    )
)


def _rest_offset() -> float:
    """Where m x'' + b (x' - v_d) + k (x - x_d) = 0 rests (x_d = 0, m = 1, k = 9, b = 6,
    v_d = -1.5)."""
    return float(model.steady_state(1.0, 9.0, 6.0, 0.0, -1.5))


target_for_rest = register(
    Question(
        "target_for_rest",
        "number",
        NOTEBOOK,
        reference=lambda: -_rest_offset(),
        rtol=0.001,
        atol=0.001,
        unit="m",
        hints=(
            Hint(
                lambda: _rest_offset(),
                "that is where the particle rests with the target at 0. To bring it back to 0, "
                "move the target the other way.",
            ),
            Hint(
                0.0,
                "that is Misconception III: with the v_d term the particle does not rest at x_d; "
                "the target has to be moved to make up for it.",
            ),
            Hint(
                lambda: -(6.0 * -1.5 / 1.0),
                "b v_d / m is the paper's typo: it is an acceleration, not a length. The resting "
                "offset is b v_d / k.",
            ),
            Hint(
                1.5,
                "that is -v_d, a velocity, not a position: check the units. The resting offset is "
                "b v_d / k.",
            ),
        ),
    )
)


def _ref_pd_force(x, v, x_d, v_d, k, b):
    return float(model.pd_force(x, v, x_d, v_d, k, b))


def _cases_pd_force(rng):
    out = [
        case(x=0.4, v=-0.3, x_d=1.5, v_d=0.8, k=6.0, b=2.5),
        case(x=1.0, v=0.0, x_d=0.0, v_d=-1.0, k=4.0, b=2.0),
        case(x=0.0, v=1.0, x_d=2.0, v_d=0.5, k=10.0, b=3.0),
    ]
    for _ in range(12):
        x, v, xd, vd = (float(a) for a in rng.uniform(-2, 2, 4))
        out.append(
            case(
                x=x,
                v=v,
                x_d=xd,
                v_d=vd,
                k=float(rng.uniform(0.5, 100)),
                b=float(rng.uniform(0.1, 20)),
            )
        )
    return out


pd_force = register(
    Exercise(
        "pd_force",
        ("x", "v", "x_d", "v_d", "k", "b"),
        _ref_pd_force,
        _cases_pd_force,
        "float",
        notebook=NOTEBOOK,
        forbidden=("pdlib.model.pd_force", "pdlib.model.pd_force_unchecked"),
        answer="the force (in N)",
        mistakes=[
            Mistake(
                "ignores v_d",
                lambda x, v, x_d, v_d, k, b: k * (x_d - x) - b * v,
                "your force ignores the desired velocity: the damper acts on the velocity error, "
                "b (v_d - v).",
            ),
            Mistake(
                "spring sign",
                lambda x, v, x_d, v_d, k, b: k * (x - x_d) + b * (v_d - v),
                "the spring pushes the wrong way: it must pull the particle towards x_d, "
                "k (x_d - x).",
            ),
            Mistake(
                "damper sign",
                lambda x, v, x_d, v_d, k, b: k * (x_d - x) + b * (v - v_d),
                "the damper has the wrong sign: it must oppose the velocity error, b (v_d - v).",
            ),
            Mistake(
                "per unit mass",
                lambda x, v, x_d, v_d, k, b: k * (x_d - x) * b,
                "the spring and damper terms are added, not multiplied: k (x_d - x) + b (v_d - v).",
            ),
        ],
    )
)


desired_velocity_push = register(
    Question(
        "desired_velocity_push",
        "choice",
        NOTEBOOK,
        options=("a", "b", "c", "d"),
        key="37b183188aeaa83dfba3f70fc1a6fddf766b149e55e48c8bbda534c18b37854b",
        feedback={
            "0d486d8a56f34de39c02e1a4eb2128a2ddfa8c39501a1dad84c05d67215d035f":
                "Pulling towards the target position is the spring's job, k (x_d - x). The b v_d "
                "part does not depend on where the particle is: it points along the reference's "
                "velocity.",
            "b54ae4be616de1cfc8ce658e6ef19e26af81d05f9bd1101af07dc205941d805e":
                "The part that opposes the particle's motion is -b v, the damper on its own "
                "velocity. The b v_d part is constant along the reference's velocity: it pushes "
                "with the reference, not against the particle.",
            "f6b365992395bf6a047e9c35aeb03259e203eb16c26a4afa66f852f02af467e6":
                "The whole damper term b (v_d - v) vanishes when v = v_d, and that is why b v_d "
                "helps: without it the damper -b v brakes a particle that keeps up, and the spring "
                "needs a lag of b v_d / k behind the reference to overcome that brake.",
        },
    )
)
