"""Scenes that the tests run through both trunkrs and the independent NumPy/SciPy model of
reference_model.py: their scenario text, a random free chain and the suite's contact scene."""

from __future__ import annotations

import numpy as np
import trunkrs
from reference_model import RefChain, RefContact, RefResult, simulate_ref

#: Mass models the free-chain cases cycle through.
MODELS = ("center", "tip", "rod")
#: The contact scene's obstacle (x, y, radius), m.
OBSTACLES = [(0.08, 0.12, 0.03)]


def toml_list(v: np.ndarray) -> str:
    return "[" + ", ".join(repr(float(x)) for x in v) + "]"


def scenario_text(
    chain: RefChain,
    model: str,
    theta0: np.ndarray,
    omega0: np.ndarray,
    torque: float,
    obstacles: list[tuple[float, float, float]],
    contact: RefContact,
    gravity: tuple[float, float],
    duration: float,
    rtol: float,
) -> str:
    friction = "inf" if np.isinf(contact.friction) else repr(contact.friction)
    text = f"""
[chain]
link_lengths = {toml_list(chain.lengths)}
link_masses = {toml_list(chain.masses)}
mass_model = "{model}"
damping = {toml_list(chain.damping)}
stiffness = {toml_list(chain.stiffness)}
[start]
angles = {toml_list(theta0)}
rates = {toml_list(omega0)}
[torque]
kind = "constant"
value = {torque!r}
[contact]
stiffness = {contact.stiffness!r}
damping = {contact.damping!r}
friction = {friction}
[sim]
duration = {duration!r}
output_dt = 0.005
gravity = [{gravity[0]!r}, {gravity[1]!r}]
rtol = {rtol!r}
atol = {rtol * 1e-2!r}
"""
    for x, y, r in obstacles:
        text += f"[[obstacle]]\nx = {x!r}\ny = {y!r}\nradius = {r!r}\n"
    return text


def random_chain(rng: np.random.Generator, n: int, model: str) -> RefChain:
    lengths = rng.uniform(0.02, 0.06, n)
    masses = rng.uniform(0.001, 0.006, n)
    com = np.full(n, 1.0 if model == "tip" else 0.5)
    inertia = masses * lengths**2 / 12.0 if model == "rod" else np.zeros(n)
    return RefChain(
        lengths=lengths,
        masses=masses,
        com_fractions=com,
        inertias=inertia,
        damping=rng.uniform(0.0, 5e-3, n),
        stiffness=rng.uniform(0.0, 2e-2, n),
        rest_angles=np.zeros(n),
    )


def with_method(text: str, method: str | None) -> str:
    """``text`` with ``[sim] method`` set (None: the default method)."""
    if method is None:
        return text
    return text.replace("[sim]\n", f'[sim]\nmethod = "{method}"\n', 1)


def run_free_chain(
    seed: int, model: str, method: str | None = None
) -> tuple[trunkrs.Trajectory, RefResult, int]:
    """A random free chain (2-12 links, random start, torque and gravity, 0.2 s at rtol 1e-9)
    simulated by trunkrs with ``method`` and by the reference model (rtol 1e-10); returns both
    and the link count."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 13))
    chain = random_chain(rng, n, model)
    theta0 = rng.uniform(-1.0, 1.0, n)
    omega0 = rng.uniform(-3.0, 3.0, n)
    torque = float(rng.uniform(-0.02, 0.02))
    gravity = (float(rng.uniform(-5, 5)), float(rng.uniform(-5, 5)))
    contact = RefContact()
    text = scenario_text(chain, model, theta0, omega0, torque, [], contact, gravity, 0.2, 1e-9)
    ours = trunkrs.simulate(trunkrs.Scenario.from_toml(with_method(text, method), f"seed {seed}"))
    ref = simulate_ref(
        chain, theta0, omega0, torque, np.zeros((0, 3)), contact, gravity, 0.2, 0.005, 1e-10, 1e-12
    )
    return ours, ref, n


def contact_chain() -> RefChain:
    """The contact scene's chain: 5 links, 0.2 m, 0.015 kg, damping 5e-3 N·m·s/rad."""
    return RefChain.uniform(5, 0.2, 0.015, "center", damping=5e-3)


def run_contact_scene(
    friction: float, method: str | None = None
) -> tuple[trunkrs.Trajectory, RefResult]:
    """The contact scene (5 links at 4 rad/s from straight, 0.03 N·m, one obstacle, 0.25 s at
    rtol 1e-8) with friction μ, simulated by trunkrs with ``method`` and by the reference model."""
    chain = contact_chain()
    theta0 = np.zeros(5)
    omega0 = np.full(5, 4.0)
    contact = RefContact(friction=friction)
    text = scenario_text(
        chain, "center", theta0, omega0, 0.03, OBSTACLES, contact, (0, 0), 0.25, 1e-8
    )
    ours = trunkrs.simulate(trunkrs.Scenario.from_toml(with_method(text, method), "contact"))
    ref = simulate_ref(
        chain,
        theta0,
        omega0,
        0.03,
        np.array(OBSTACLES),
        contact,
        (0.0, 0.0),
        0.25,
        0.005,
        1e-8,
        1e-10,
    )
    return ours, ref
