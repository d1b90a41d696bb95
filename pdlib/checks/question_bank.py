"""The checked questions of the exercise notebooks, registered in :data:`~.questions.QUESTIONS`.

Each multiple-choice question stores its right option only as :func:`pdlib.checks.questions.key`
of it, and the feedback on each wrong option under that option's key, in no particular order;
the options' texts are in the notebooks. Each number question computes its expected value and
its known wrong values with pdlib, from the parameters its notebook states (repeated here).
"""

from __future__ import annotations

import math

from .. import bvp, model, settling, stability
from .questions import Hint, Question, register

_SPRING = "01_spring_mass_exercises"
_END = "03_end_condition_exercises"
_ARRIVAL = "04_arrival_time_exercises"
_DESIRED = "05_desired_velocity_exercises"
_DISCRETE = "06_discrete_simulation_exercises"
_BVP = "08_boundary_value_exercises"
_ARM = "09_articulated_exercises"
_ENGINES = "10_engine_springs_exercises"


def _settling_ratio(factor: float) -> float:
    """t(factor k) / t(k), critically damped from rest: m = 1, k = 4, x0 = 1, eps = 0.01."""
    m, k, x0, eps = 1.0, 4.0, 1.0, 0.01
    times = [settling.time_to_within(eps, x0, 0.0, m, s * k, model.critical_damping(m, s * k))
             for s in (1.0, factor)]
    return float(times[1] / times[0])


def _rest_offset() -> float:
    """Where m x'' + b (x' - v_d) + k (x - x_d) = 0 rests: x_d = 0, m = 1, k = 9, b = 6, v_d = -1.5."""
    return float(model.steady_state(1.0, 9.0, 6.0, 0.0, -1.5))


def _stiffest_at_60hz() -> float:
    """The stiffest k/m semi-implicit Euler steps stably at 60 Hz without damping (1/s^2)."""
    return float(stability.max_stiffness("semi_implicit_euler", 0.0, 1.0 / 60.0))


def _arrival_k(v0: float) -> float:
    """The critically damped stiffness that puts x0 = 1 at eps = 0.05 from 0 at T = 1 (m = 1)."""
    return float(bvp.arrival_gains(1.0, v0, 0.0, 1.0, 0.05, 1.0)[0])


elbow_overshoot = register(Question(
    "elbow_overshoot", "choice", _SPRING, options=("a", "b", "c", "d"),
    key="c6869b9283186291d56c2b3fd25aa53eeac95b63cc0f8055ba99cb17a9195540",
    feedback={
        "17fa6787af3f797d3f1cc659412ee0f4297f3fd6552b3b3e59cba198c64ebb42":
            "A few percent is the overshoot of a clearly underdamped spring (4.6 % at zeta = 0.7). "
            "The overshoot, exp(-pi zeta / sqrt(1 - zeta^2)) of the distance, collapses as zeta "
            "approaches 1: at zeta = 0.999 it is about 3e-31, nothing anyone could see.",
        "81ddd203c37d4ebc4616ad46ca51d3cdb8135fe76d230b01e4b6a3622120d550":
            "Strictly, zeta < 1 is underdamped: the particle does cross the target, by about 3e-31 "
            "of the distance. Critical damping is a single value, not a band, which is why code "
            "that sorts gains into regimes needs a tolerance.",
        "de8241bb42fc2ada461c4decdb505c401fbe9dc484b6423c6c1e07905c2d671b":
            "It does oscillate around the target, but the oscillation decays like exp(-zeta "
            "omega_0 t) and its first overshoot is already about 3e-31 of the distance: to the eye "
            "it settles like the critically damped spring.",
    },
))

units_catch = register(Question(
    "units_catch", "choice", _SPRING, options=("a", "b", "c", "d"),
    key="84f445355567e5a557462a21307fc4cad50dac6e69a06801c30113293ba7bb46",
    feedback={
        "305cbd32b902ebc21e29dc69f1768e0ba3f27bfa282cf9717ae261024d374672":
            "2 m sqrt(k) has units kg^(3/2)/s, not kg/s: a unit check catches it.",
        "3955f5573eb9b93d863b4cd1f64036ba50f1f41bd9de23d12f3c8b9c3fa41d08":
            "2 k m has units kg^2/s^2, not kg/s: a unit check catches it.",
        "faf2076c558999808beb09d3330c20ec53d14257baef8eeb7c34c940c422900c":
            "2 sqrt(k/m) has units 1/s (it is twice the natural frequency): a unit check catches "
            "it. Damping b has units kg/s, as sqrt(k m) does.",
    },
))

crossing_velocity = register(Question(
    "crossing_velocity", "choice", _SPRING, options=("a", "b", "c", "d"),
    key="d53fc74e5d66742078224b5f16d7db2651040947b1e060477a2e5842e69b7922",
    feedback={
        "3d7925a36b9cd310f21b82677c3c54fea62d15ac9b6f0bef3d6efb593047cad8":
            "'Critically damped never overshoots' holds for a particle released from rest, not for "
            "every start: x(t) = e^{-g t} (x0 + (v0 + g x0) t) is zero at t = -x0 / (v0 + g x0), "
            "which is positive when the particle is thrown at the target fast enough.",
        "81e3743d062e547fab67968219114570b95a069c48682fbf485b5475490e7323":
            "The coefficient of t in the critically damped solution is v0 + g x0 with g = "
            "sqrt(k/m), not v0 + 2 g x0: check x'(0) = v0 by differentiating e^{-g t} (x0 + (v0 + "
            "g x0) t).",
        "9232e6a7eb2ab8684e156295f4342a572fb82cfafcd2a91a06e77103cf27126c":
            "A gentle push towards the target is not enough: the zero of x0 + (v0 + g x0) t, t = "
            "-x0 / (v0 + g x0), is positive only when v0 + g x0 < 0, that is v0 < -g x0.",
    },
))

stiffer_settling_ratio = register(Question(
    "stiffer_settling_ratio", "number", _END, reference=lambda: _settling_ratio(2.0),
    rtol=0.005, atol=0.0, unit="", hints=(
        Hint(0.5,
             "you halved the time, as if it scaled with 1/k. It scales with 1/g = sqrt(m/k): "
             "doubling k divides it by sqrt(2)."),
        Hint(0.25,
             "the time scales with 1/g = sqrt(m/k), not with 1/k^2."),
        Hint(1.0,
             "stiffer does arrive sooner: the whole critically damped curve is the same shape in "
             "the time g t, with g = sqrt(k/m)."),
        Hint(math.sqrt(2.0),
             "that is the inverse: a stiffer spring arrives sooner, so the ratio t(2k) / t(k) is "
             "below 1."),
        Hint(2.0,
             "a stiffer spring arrives sooner, not later: the time scales with 1/g = sqrt(m/k)."),
    ),
))

underdamped_at_target = register(Question(
    "underdamped_at_target", "choice", _END, options=("a", "b", "c", "d"),
    key="61bfb22c534068691385098d37e2c3ca8d864b83a8ba697f273ab520388b09bd",
    feedback={
        "020bd75abf6bc63dc3f8d7850b99fddb64bb46e3fb7d36d247ec79bd1d4f51b5":
            "Misconception I is about coming to rest at x_d, not about passing it: an underdamped "
            "particle released from rest first passes through its target about a quarter of a "
            "damped period later, and again and again after that.",
        "cd745db4d8c0befb272ea18fbca534bc64a056e66de2e957d853aab1e74cec94":
            "That is Misconception I itself: the PD equation is an initial-value problem whose "
            "solution approaches x_d only as t goes to infinity. Each time this particle is at x_d "
            "its velocity is not zero, so it does not stop there.",
        "d845838fbb04afac2c2fc8f13efec53cb6f8b49b3ca2cbb46ba60b5349655f53":
            "Passing once and creeping back is what an overdamped or critically damped particle "
            "thrown hard at its target does. An underdamped one oscillates: it passes x_d "
            "infinitely many times, each time with less speed, and never stops there.",
    },
))

closer_start_settles = register(Question(
    "closer_start_settles", "choice", _ARRIVAL, options=("a", "b", "c", "d"),
    key="d80a737bd0572bcc854ecbc7392819a63fcb0704c00b7d1e82a9481ff898abca",
    feedback={
        "38307fc96ec2a3ddf18ffdfd2d467aeb93c81878d2d88e0c4f008617aa588892":
            "That is Misconception II: the gains alone do not set the arrival time. With the same "
            "spring, the time to settle within eps depends on where (and how fast) the particle "
            "starts.",
        "3d3eadfc08b39260b6b77d6a0310dc2b8d7d0064785a87c98396641ebb6c6e09":
            "The distance decays exponentially, not linearly: starting ten times closer saves a "
            "roughly fixed amount of time (about ln(10) / g, less the polynomial factor's help), "
            "not nine tenths of it.",
        "ffd52ea1cb0dfe2637cc191391a008410462946a534305f907323e07021e828e":
            "Both start at rest, so neither has a run-up; the particle that starts farther away "
            "has to shrink its distance by a larger factor before it is within eps, and takes "
            "longer.",
    },
))

rest_with_desired_velocity = register(Question(
    "rest_with_desired_velocity", "choice", _DESIRED, options=("a", "b", "c", "d"),
    key="fdb0784d8228dd251523b65467fa392c2749fae7508ab3920a35ca1be743c89d",
    feedback={
        "57b640c39ae7180412f5149fab9316c4ca09ddbd96cfac9ad22695aa86944105":
            "b v_d / m is the paper's typo: check the units, it is an acceleration (m/s^2), not a "
            "length. At rest the spring force k (x - x_d) balances b v_d, so the offset is b v_d / "
            "k.",
        "870711cac4dffb58c4ca86848d46952ccaffd39f017406d872ed61b3f125039a":
            "That is Misconception III: the desired-velocity term does not leave the target alone. "
            "At rest the damper still pushes with b (0 - v_d), and the spring must balance that "
            "push away from x_d.",
        "eb82270a266c913c036fd60a2f9ec425930ecae9747ca5bf0798184ced3e1565":
            "That is Misconception III: v_d is not an end velocity. A spring anchored at x_d "
            "cannot let the particle move away for ever, and with a spring the particle comes to "
            "rest; v_d only shifts where.",
    },
))

target_for_rest = register(Question(
    "target_for_rest", "number", _DESIRED, reference=lambda: -_rest_offset(),
    rtol=0.001, atol=0.001, unit="m", hints=(
        Hint(lambda: _rest_offset(),
             "that is where the particle rests with the target at 0. To bring it back to 0, move "
             "the target the other way."),
        Hint(0.0,
             "that is Misconception III: with the v_d term the particle does not rest at x_d; the "
             "target has to be moved to make up for it."),
        Hint(lambda: -(6.0 * -1.5 / 1.0),
             "b v_d / m is the paper's typo: it is an acceleration, not a length. The resting "
             "offset is b v_d / k."),
        Hint(1.5,
             "that is -v_d, a velocity, not a position: check the units. The resting offset is b "
             "v_d / k."),
    ),
))

desired_velocity_push = register(Question(
    "desired_velocity_push", "choice", _DESIRED, options=("a", "b", "c", "d"),
    key="37b183188aeaa83dfba3f70fc1a6fddf766b149e55e48c8bbda534c18b37854b",
    feedback={
        "0d486d8a56f34de39c02e1a4eb2128a2ddfa8c39501a1dad84c05d67215d035f":
            "Pulling towards the target position is the spring's job, k (x_d - x). The b v_d part "
            "does not depend on where the particle is: it points along the reference's velocity.",
        "b54ae4be616de1cfc8ce658e6ef19e26af81d05f9bd1101af07dc205941d805e":
            "The part that opposes the particle's motion is -b v, the damper on its own velocity. "
            "The b v_d part is constant along the reference's velocity: it pushes with the "
            "reference, not against the particle.",
        "f6b365992395bf6a047e9c35aeb03259e203eb16c26a4afa66f852f02af467e6":
            "The whole damper term b (v_d - v) vanishes when v = v_d, and that is why b v_d helps: "
            "without it the damper -b v brakes a particle that keeps up, and the spring needs a "
            "lag of b v_d / k behind the reference to overcome that brake.",
    },
))

explicit_euler_energy = register(Question(
    "explicit_euler_energy", "choice", _DISCRETE, options=("a", "b", "c", "d"),
    key="bdd8b52754fc3717181363751382ae35f116b12efc325da61a596e8fa4980838",
    feedback={
        "3cff4ff31a02d236bdaeb4c0806e32940d732faf3048d185cc0eca67866a20b1":
            "The other way around: explicit Euler, which moves the position with the old velocity, "
            "gains energy at every step; semi-implicit Euler keeps it bounded while dt omega < 2.",
        "e5321f6f552a9021115211498ec615a872173a0672a5fc15481d8d13288dd508":
            "Neither method damps an undamped spring: explicit Euler's energy grows by the factor "
            "1 + (dt omega)^2 every step, and semi-implicit Euler's stays within a band around its "
            "start (its step has determinant 1: it preserves area in phase space).",
        "f9cc612c96ad877db73cb41a4b58dc27471f5ee1e96f977ead5353254d7a8ca2":
            "The order of the two updates matters: explicit Euler moves the position with the old "
            "velocity, and each of its steps multiplies omega^2 x^2 + v^2 by exactly 1 + (dt "
            "omega)^2, so its energy grows without bound.",
    },
))

stiffest_at_60hz = register(Question(
    "stiffest_at_60hz", "number", _DISCRETE, reference=_stiffest_at_60hz,
    rtol=0.001, atol=0.0, unit="1/s^2", hints=(
        Hint(120.0,
             "that is the largest natural frequency omega_0 = sqrt(k/m) (rad/s); the stiffness per "
             "unit mass is its square."),
        Hint(3600.0,
             "that is (1/dt)^2: the limit is dt omega_0 < 2, so k/m < (2/dt)^2."),
        Hint(28800.0,
             "(2 sqrt(2) / dt)^2 is RK4's limit, not semi-implicit Euler's."),
        Hint(0.0,
             "explicit Euler has no stable step for an undamped spring; semi-implicit Euler does, "
             "dt omega_0 < 2."),
    ),
))

damping_and_step = register(Question(
    "damping_and_step", "choice", _DISCRETE, options=("a", "b", "c"),
    key="c836d443c07a0aaca733a352a0d7c56e33f048b245de185c9d2e5f4f12759039",
    feedback={
        "1dc0f3d16846a1dd3753638feedea42f079c419a89da1a1e386455c5d8bfd125":
            "That is the continuous system's intuition: damping stabilises the ODE. But the damper "
            "of semi-implicit Euler is explicit, computed from the old velocity, and it adds to "
            "the step's overshoot: at a fixed damping ratio the stable step gets shorter, and so "
            "the stiffest stable spring gets softer.",
        "5717633bcd974c88fcb5c9e98047bd8fecc6652713c502d2a93854de7374327c":
            "The limit depends on the damping ratio too, not on k/m alone: with zeta > 0 the "
            "stable step of semi-implicit Euler is shorter than the undamped 2 / omega_0 (the next "
            "exercise finds by how much).",
    },
))

stiffness_moving_away = register(Question(
    "stiffness_moving_away", "number", _BVP, reference=lambda: _arrival_k(2.0),
    rtol=0.001, atol=0.0, unit="N/m", hints=(
        Hint(lambda: _arrival_k(0.0),
             "that is the stiffness for a particle starting at rest: the same arrival from another "
             "initial velocity needs another spring (Misconception II)."),
        Hint(lambda: _arrival_k(-2.0),
             "that is the stiffness for v0 = -2 m/s, towards the target; this particle moves away "
             "from it, so it needs a stiffer spring."),
        Hint(lambda: math.sqrt(_arrival_k(2.0)),
             "that is the exponent g; the stiffness is k = m g^2."),
    ),
))

gravity_sag = register(Question(
    "gravity_sag", "choice", _ARM, options=("a", "b", "c", "d"),
    key="7ff0d860f3c9468b0f01e868cbdc2010b8220a943c359dae304017061f74e0a7",
    feedback={
        "415c34e0e844097f4ced6096f7146932ea1b0b046c8bf194ec87b6e4915658e0":
            "With kd > 0 the damper takes energy out of every swing: the pendulum comes to rest, "
            "only not at q_ref.",
        "4384fd0c07d95e1dc6b2472642713a847f1263a907cb8476fbdee87ea338aea1":
            "Without the gravity term the PD part must hold the pendulum up by itself, and a "
            "spring pushes only when it is stretched: at rest kp (q_ref - q) = (g/l) sin q, so q "
            "cannot be q_ref (unless sin q_ref = 0). A steady-state error, like Misconception "
            "III's offset.",
        "eb6fad23269c5559384fb8c77500901d1dae55dc9eea97c2ce550fb081e27e80":
            "A stiffer spring needs less stretch to give the same torque: the offset, roughly "
            "(g/l) sin(q_ref) / kp, shrinks as kp grows. It never vanishes, though.",
    },
))

guard_after_crossing = register(Question(
    "guard_after_crossing", "choice", _ENGINES, options=("a", "b", "c", "d"),
    key="23fa6a256f83905c7299433a6ebf355276f7dd3c4a63e674a638ed06c86b83cb",
    feedback={
        "2ff7a44a194b9114ff34faaa4f778c0aae166fe4c3034146a54d8616e23fd316":
            "That is what the critically damped particle itself does: thrown fast enough it "
            "crosses its target once and comes back. SmoothDamp's last lines catch a step that "
            "lands past the target and replace its result.",
        "63e67ff110789e4c8132ddd81cc539c21375337562efc7031459aa4419e67411":
            "Critical damping does not prevent a crossing: a particle thrown at its target "
            "faster than omega times its distance passes it once. The step lands past the "
            "target, and the guard, not the damping, decides what is returned.",
        "61031a2c8c9b250201948589b0015114179e583f4f11b883f026231e4caaac5b":
            "The guard sets the velocity too: it returns (output - target) / dt with the output "
            "moved onto the target, which is zero. The velocity jumps to 0 in one frame.",
    },
))
