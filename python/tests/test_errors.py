"""Every bad input is a Python exception with a message that says what was wrong; the env is
left as it was."""
import numpy as np
import pytest

import fdpi_envs


@pytest.fixture
def env():
    e = fdpi_envs.make("SafetyPointGoal1-v0", num_envs=2, seed=0, threads=1)
    e.reset()
    yield e
    e.close()


def test_unknown_id_names_the_closest():
    with pytest.raises(ValueError, match="SafetyPointGoal1-v0"):
        fdpi_envs.make("SafetyPointGoal1-v1")
    with pytest.raises(ValueError, match="unknown env id"):
        fdpi_envs.make("")


@pytest.mark.parametrize("n", [0, -1])
def test_num_envs_below_one(n):
    with pytest.raises(ValueError, match="num_envs must be >= 1"):
        fdpi_envs.make("SafetyPointGoal1-v0", num_envs=n)


def test_num_envs_beyond_memory_gives_the_estimate():
    with pytest.raises(ValueError, match=r"would need about .* GiB \(4 MiB per env\)"):
        fdpi_envs.make("SafetyPointGoal1-v0", num_envs=10**9)
    with pytest.raises((TypeError, OverflowError, ValueError)):
        fdpi_envs.make("SafetyPointGoal1-v0", num_envs=10**30)


@pytest.mark.parametrize("threads", [0, -3, 10**6])
def test_bad_thread_counts(threads):
    with pytest.raises(ValueError, match="threads must be None or 1..4096"):
        fdpi_envs.make("SafetyPointGoal1-v0", threads=threads)


@pytest.mark.parametrize("seed", [-1, 2**64])
def test_bad_seeds(seed):
    with pytest.raises(ValueError, match="seed must be a non-negative integer"):
        fdpi_envs.make("SafetyPointGoal1-v0", seed=seed)
    e = fdpi_envs.make("SafetyPointGoal1-v0")
    with pytest.raises(ValueError, match="seed must be a non-negative integer"):
        e.reset(seed=seed)


def test_largest_seed_is_fine():
    fdpi_envs.make("SafetyPointGoal1-v0", seed=2**64 - 1).reset(seed=2**64 - 1)


@pytest.mark.parametrize("shape", [(2,), (1, 2), (2, 3), (2, 2, 1), (4,), ()])
def test_wrong_action_shape(env, shape):
    with pytest.raises(ValueError, match=r"actions must have shape \(2, 2\)"):
        env.step(np.zeros(shape, np.float32))


@pytest.mark.parametrize("dtype", [np.int32, np.int64, np.bool_, np.float16, np.complex64, object])
def test_wrong_action_dtype(env, dtype):
    with pytest.raises(TypeError, match="dtype float32"):
        env.step(np.zeros((2, 2), dtype=dtype))


def test_not_an_array(env):
    with pytest.raises(TypeError, match="NumPy array"):
        env.step([[0.0, 0.0], [0.0, 0.0]])
    with pytest.raises(TypeError, match="NumPy array"):
        env.step(None)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_actions_are_refused_and_nothing_moves(bad):
    a = fdpi_envs.make("SafetyPointGoal1-v0", num_envs=2, seed=4, threads=1)
    b = fdpi_envs.make("SafetyPointGoal1-v0", num_envs=2, seed=4, threads=1)
    a.reset(), b.reset()
    act = np.full((2, 2), 0.5, np.float32)
    for _ in range(3):
        a.step(act), b.step(act)
    bad_act = act.copy()
    bad_act[1, 0] = bad
    with pytest.raises(ValueError, match=r"env 1 of 2: SafetyPointGoal1-v0: non-finite action\[0\].* at step 3"):
        a.step(bad_act)
    # a float64 NaN too (rounding keeps it NaN)
    with pytest.raises(ValueError, match="non-finite"):
        a.step(bad_act.astype(np.float64))
    # neither env advanced: a and b stay in step
    oa, ob = a.step(act)[0], b.step(act)[0]
    assert np.array_equal(oa, ob)


def test_step_before_reset_and_after_close():
    e = fdpi_envs.make("SafetyPointGoal1-v0")
    with pytest.raises(RuntimeError, match="before reset"):
        e.step(np.zeros((1, 2), np.float32))
    e.reset()
    e.close()
    for call in (lambda: e.step(np.zeros((1, 2), np.float32)), lambda: e.reset(), lambda: e.render("x.svg")):
        with pytest.raises(RuntimeError, match="closed env"):
            call()
    with pytest.raises(RuntimeError, match="closed"):
        e.spec
    e.close()  # twice is fine


def test_render_refusals(tmp_path):
    loco = fdpi_envs.make("SafetyAntVelocity-v1")
    loco.reset()
    with pytest.raises(ValueError, match="navigation envs only"):
        loco.render(str(tmp_path / "a.svg"))
    with pytest.raises(ValueError, match="navigation envs only"):
        fdpi_envs.make("SafetyAntVelocity-v1", record=True)
    nav = fdpi_envs.make("SafetyPointGoal1-v0", num_envs=2)
    with pytest.raises(RuntimeError, match="before reset"):
        nav.render(str(tmp_path / "a.svg"))
    nav.reset()
    with pytest.raises(ValueError, match=r"\.svg or \.png"):
        nav.render(str(tmp_path / "a.jpg"))
    with pytest.raises(IndexError, match="out of range"):
        nav.render(str(tmp_path / "a.svg"), index=2)
    with pytest.raises(ValueError, match="pixels"):
        nav.render(str(tmp_path / "a.svg"), pixels=0)
    with pytest.raises(OSError):
        nav.render(str(tmp_path / "no" / "such" / "folder" / "a.svg"))


def test_strided_read_only_and_float64_actions_are_copied_in():
    rng = np.random.default_rng(2)
    acts = rng.uniform(-1, 1, (30, 3, 2)).astype(np.float32)
    ref = fdpi_envs.make("SafetyCarGoal1-v0", num_envs=3, seed=8, threads=1)
    alt = fdpi_envs.make("SafetyCarGoal1-v0", num_envs=3, seed=8, threads=1)
    ref.reset(), alt.reset()
    for t, a in enumerate(acts):
        want = ref.step(a)[0]
        if t % 3 == 0:  # a strided view: every other column of a wider array
            wide = np.zeros((3, 4), np.float32)
            wide[:, ::2] = a
            given = wide[:, ::2]
            assert not given.flags.c_contiguous
        elif t % 3 == 1:  # read-only, Fortran order
            given = np.asfortranarray(a)
            given.flags.writeable = False
        else:  # float64 holding the same float32 values
            given = a.astype(np.float64)
        assert np.array_equal(alt.step(given)[0], want)
