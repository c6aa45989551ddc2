"""Gymnasium ids of the environment (registered on ``import vtenv`` when gymnasium is installed).

``gymnasium.make("vtenv/YawDamper-v0", **options)``, or ``"vtenv:vtenv/YawDamper-v0"`` from a
process that has not imported vtenv (gymnasium imports the module ``vtenv`` first, which
registers). A change to the dynamics, reward or observation bumps the version (design habit 9).
"""

from __future__ import annotations

ENTRY_POINT = "vtenv.env.yaw_damper:YawDamperEnv"
#: ``gymnasium.make_vec(id, num_envs=B, **options)``: the batched environment (one jitted call
#: steps all B cars; vtenv/env/vector.py). ``vectorization_mode="sync"`` still gives
#: gymnasium's SyncVectorEnv of single environments.
VECTOR_ENTRY_POINT = "vtenv.env.vector:YawDamperVectorEnv"

#: id -> default options (the caller's keyword arguments override them).
ENV_IDS = {
    "vtenv/YawDamper-v0": {},
    "vtenv/YawDamperHighSpeed-v0": {"scenario": "hunting_high_speed"},
}


def register_envs() -> None:
    """Register every id once (idempotent: re-importing does not re-register)."""
    import gymnasium

    for env_id, kwargs in ENV_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(
                id=env_id,
                entry_point=ENTRY_POINT,
                vector_entry_point=VECTOR_ENTRY_POINT,
                kwargs=dict(kwargs),
                # gymnasium's PassiveEnvChecker marks its first reset as checked before calling
                # it: a first reset that raises (a bad seed, a ValueError by design) leaves the
                # wrapper without its reset data, and the next valid step fails with a TypeError
                # in the checker. The environment is checked by the tests instead (check_env,
                # gymnasium's and SB3's, in tests/env/test_env_api.py).
                disable_env_checker=True,
            )
