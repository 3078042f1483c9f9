"""voxelgym.evogym against EvoGym 2.0.0's own answers (tests/data/evogym_api.json, recorded by
tests/oracle/make_api_cases.py), a custom env the EvoGym way, and bad input (issue 30)."""

from __future__ import annotations

import json
import random
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from voxelgym import evogym
from voxelgym import taskspec as ts
from voxelgym.evogym import EvoSim, EvoViewer, EvoWorld, WorldObject
from voxelgym.evogym.envs import BenchmarkBase

DATA = json.loads((Path(__file__).parent / "data" / "evogym_api.json").read_text())
WORLDS = Path(BenchmarkBase.DATA_PATH)


def actions(t: int, n: int) -> np.ndarray:
    k = (t + 3 * np.arange(n)) % 20
    return 0.6 + np.abs(k - 10) / 10


def pairs(conn) -> list:
    return sorted(sorted(int(v) for v in p) for p in np.asarray(conn).T.tolist())


SIM = json.loads((Path(__file__).parent / "data" / "evogym_sim.json").read_text())


def test_the_reset_orientation_is_evogym_s_to_the_bit():
    """EvoGym's reset orientation is a sum of dot products that round above 1 and are clamped
    (physics §6): 60 bodies of six shapes, each EvoGym's value bit for bit."""
    for case in SIM["reset"]:
        world = EvoWorld.from_json(str(WORLDS / "Walker-v0.json"))
        world.add_from_array("robot", np.array(case["body"]), 1, 1,
                             connections=np.array(case["connections"]))  # fmt: skip
        ours = EvoSim(world).object_orientation_at_time(0, "robot")
        assert ours.hex() == case["orientation"], case["body"]
    assert len({c["orientation"] for c in SIM["reset"]}) > 30  # not one value


@pytest.mark.parametrize("case", SIM["revert"], ids=lambda c: f"back_to{c['back_to']}")
def test_revert_goes_back_to_any_stored_time_as_evogym_s_does(case):
    """EvoGym's ``revert(t)``: the time is t, later times are gone (read: EvoGym's ValueError),
    each point's finite-difference velocity restarts at its RK4 velocity, and stepping on
    gives EvoGym's second pass (which differs from its first where a contact reads that
    velocity: recorded in one case). A time never stored is refused in one line."""
    world = EvoWorld.from_json(str(WORLDS / "Walker-v0.json"))
    world.add_from_array("robot", np.array(case["body"]), 1, 1)
    sim = EvoSim(world)
    acts = np.array(case["actions"])
    for a in acts:
        sim.set_action("robot", a)
        sim.step()
    back_to, kept = case["back_to"], sim.pos_at_time(case["back_to"])
    with pytest.raises(ValueError, match=r"time 75 is outside valid range \[0, 60\]"):
        sim.revert(75)
    assert sim.get_time() == 60
    sim.revert(back_to)
    assert sim.get_time() == back_to
    np.testing.assert_array_equal(sim.pos_at_time(back_to), kept)
    with pytest.raises(ValueError, match=rf"time {back_to + 1} is outside valid range"):
        sim.pos_at_time(back_to + 1)
    for a in acts[back_to:]:
        sim.set_action("robot", a)
        sim.step()
    np.testing.assert_allclose(sim.pos_at_time(60), case["pos"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(sim.vel_at_time(60), case["vel"], rtol=0, atol=1e-6)
    sim.revert(0)
    np.testing.assert_array_equal(sim.pos_at_time(0), EvoSim(world).pos_at_time(0))


def test_the_oracle_records_a_revert_whose_second_pass_differs():
    assert any(c["first_pass_moved"] > 1e-3 for c in SIM["revert"])


def test_the_orientation_formula_is_evogym_s_to_the_bit():
    """voxelsim.orientation on EvoGym's own point positions (its engine's lengths) of turned
    bodies after 100 steps gives EvoGym's orientation bit for bit."""
    import voxelsim as vs

    for case in SIM["turned"]:
        points = np.array([float.fromhex(v) for v in case["points"]]).reshape(-1, 2)
        initial = np.array([float.fromhex(v) for v in case["initial"]]).reshape(-1, 2)
        assert vs.orientation(points, initial).hex() == case["orientation"]


@pytest.mark.parametrize("case", DATA["utils"]["sample"], ids=lambda c: f"seed{c['seed']}")
def test_sample_robot_draws_evogym_s_bodies_from_the_same_seed(case):
    random.seed(case["seed"])
    if case["pd"] is None:
        body, conn = evogym.sample_robot((5, 5))
    else:
        body, conn = evogym.sample_robot(tuple(case["shape"]), np.array(case["pd"]))
    np.testing.assert_array_equal(body, case["body"])
    np.testing.assert_array_equal(conn, case["connections"])
    assert body.dtype == np.float64  # EvoGym's sampler returns floats


def test_utils_agree_on_every_grid():
    for case in DATA["utils"]["grids"]:
        grid = np.array(case["grid"])
        assert evogym.is_connected(grid) == case["connected"], grid
        assert evogym.has_actuator(grid) == case["actuator"], grid
        assert evogym.hashable(grid) == case["hash"]
        full = evogym.get_full_connectivity(grid)
        np.testing.assert_array_equal(full, np.array(case["full"]).reshape(full.shape))
        assert full.shape[0] == 2


@pytest.mark.parametrize("case", DATA["worlds"], ids=lambda c: c["file"])
def test_worlds_from_json_have_evogym_s_layout(case):
    world = EvoWorld.from_json(str(WORLDS / case["file"]))
    assert [world.grid_size.x, world.grid_size.y] == case["size"]
    assert int(world.grid.sum()) == case["grid_sum"]
    assert set(world.objects) == set(case["objects"])
    for name, want in case["objects"].items():
        obj = world.objects[name]
        assert list(obj.get_pos()) == want["pos"]
        assert [obj.grid_size.x, obj.grid_size.y] == want["size"]
        np.testing.assert_array_equal(obj.get_structure(), want["structure"])
        assert pairs(obj.get_connections()) == want["pairs"]


def _world(label: str, robots: dict) -> EvoWorld:
    if label == "carrier":
        world = EvoWorld.from_json(str(WORLDS / "Carrier-v0.json"))
        world.add_from_array("robot", np.array(robots["robot"]), 1, 1)
        return world
    world = EvoWorld.from_json(str(WORLDS / "Walker-v0.json"))
    if label == "walker":
        body = np.array(robots["robot"])
        world.add_from_array("robot", body, 1, 1, connections=evogym.get_full_connectivity(body))
    else:
        world.add_from_array("left", np.array(robots["left"]), 2, 1)
        world.add_from_array("right", np.array(robots["right"]), 12, 1)
    return world


@pytest.mark.parametrize("case", DATA["sims"], ids=lambda c: c["label"])
def test_evosim_gives_evogym_s_numbers(case):
    sim = EvoSim(_world(case["label"], case["robots"]))
    for r in case["robots"]:
        np.testing.assert_array_equal(sim.get_actuator_indices(r), case["indices"][r])
        assert sim.get_dim_action_space(r) == case["dims"][r]
    unstable = []
    steps = len(case["unstable"])
    for t in range(steps + 1):
        want = case["at"].get(str(t))
        if want is not None:
            assert sim.get_time() == want["time"]
            np.testing.assert_allclose(sim.pos_at_time(sim.get_time()), want["pos"],
                                       rtol=0, atol=1e-9)  # fmt: skip
            np.testing.assert_allclose(sim.vel_at_time(sim.get_time()), want["vel"],
                                       rtol=0, atol=1e-6)  # fmt: skip
            for r, theta in want["orientation"].items():
                ours = sim.object_orientation_at_time(sim.get_time(), r)
                if t == 0:  # clamped rounding noise, in EvoGym's order (physics §6)
                    assert ours == theta
                else:
                    assert ours == pytest.approx(theta, abs=1e-9)
        if t == steps:
            break
        for r in case["robots"]:
            sim.set_action(r, actions(t, sim.get_dim_action_space(r)))
        unstable.append(sim.step())
    assert unstable == case["unstable"]
    np.testing.assert_allclose(sim.pos_at_time(0), case["at"]["0"]["pos"], rtol=0, atol=1e-12)
    sim.reset()
    assert sim.get_time() == case["time_after_reset"] == 0


def test_a_typical_evogym_script_runs_with_the_import_changed(tmp_path):
    """EvoGym's README example: world from JSON, robot added, EvoSim stepped with random
    actions, the viewer rendering to an array, with ``evogym`` -> ``voxelgym.evogym``."""
    world = EvoWorld.from_json(str(WORLDS / "Walker-v0.json"))
    random.seed(0)
    robot_structure, robot_connections = evogym.sample_robot((5, 5))
    world.add_from_array("robot", robot_structure, 1, 1, connections=robot_connections)
    sim = EvoSim(world)
    sim.reset()
    viewer = EvoViewer(sim)
    viewer.track_objects("robot")
    frames = []
    for _ in range(20):
        n = sim.get_dim_action_space("robot")
        sim.set_action("robot", np.random.uniform(0.6, 1.6, n))  # noqa: NPY002 (EvoGym's example)
        sim.step()
        frames.append(viewer.render("img"))
    assert frames[-1].shape == (600, 1200, 3)
    assert frames[-1].dtype == np.uint8
    assert (frames[-1] != frames[-1][0, 0]).any()  # something drawn on the background
    world.save_json(tmp_path / "saved.json")
    assert set(EvoWorld.from_json(str(tmp_path / "saved.json")).objects) == {"robot", "ground"}


class Stand(BenchmarkBase):
    """EvoGym's custom-env tutorial pattern: a world file, a robot, reward for rising."""

    def __init__(self, body, connections=None, render_mode=None, render_options=None):
        self.world = EvoWorld.from_json(str(Path(self.DATA_PATH) / "Walker-v0.json"))
        self.world.add_from_array("robot", body, 1, 1, connections=connections)
        BenchmarkBase.__init__(self, self.world, render_mode, render_options)
        n = self.get_actuator_indices("robot").size
        points = self.object_pos_at_time(self.get_time(), "robot").size
        self.action_space = gym.spaces.Box(0.6, 1.6, (n,), np.float64)
        self.observation_space = gym.spaces.Box(-100.0, 100.0, (2 + points + 5,), np.float64)

    def _obs(self):
        return np.concatenate((self.get_vel_com_obs("robot"), self.get_relative_pos_obs("robot"),
                               self.get_floor_obs("robot", ["ground"], 2)))  # fmt: skip

    def step(self, action):
        before = np.mean(self.object_pos_at_time(self.get_time(), "robot"), 1)
        done = super().step({"robot": action})
        after = np.mean(self.object_pos_at_time(self.get_time(), "robot"), 1)
        return self._obs(), float(after[1] - before[1]), bool(done), False, {}

    def reset(self, seed=None, options=None):
        super().reset(seed=seed, options=options)
        return self._obs(), {}


@pytest.mark.filterwarnings("ignore:.*symmetric and normalized space:UserWarning")
def test_a_custom_env_written_the_evogym_way_runs_renders_and_passes_check_env():
    gym.register(id="StandTest-v0", entry_point=Stand, max_episode_steps=50)
    body = np.array([[3, 3, 3], [4, 0, 4], [4, 0, 4]])
    env = gym.make("StandTest-v0", body=body, render_mode="img")
    check_env(env.unwrapped, skip_render_check=True)
    env.reset(seed=0)
    obs, _reward, *_ = env.step(np.full(env.action_space.shape, 1.2))
    assert np.isfinite(obs).all()
    assert env.render().shape == (600, 1200, 3)


def test_importing_envs_registers_every_task_under_its_plain_id():
    import voxelgym
    import voxelgym.evogym.envs

    assert set(evogym.BASELINE_ENV_NAMES) == set(voxelgym.TASKS)
    body = np.array([[3, 3, 3], [4, 2, 4], [4, 0, 4]])
    for name in evogym.BASELINE_ENV_NAMES:
        env = gym.make(name, body=body)
        assert env.unwrapped.task.id == name
        assert env.spec.max_episode_steps == voxelgym.TASKS[name].max_episode_steps


def test_bad_input_is_one_clear_line(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        EvoWorld.from_json(str(tmp_path / "missing.json"))
    bad = tmp_path / "bad.json"
    bad.write_text('{"grid_width": 3, "grid_height": 1, "objects": {"a": {"indices": [0]}}}')
    with pytest.raises(ValueError, match=r"bad\.json: objects\.a: field 'types'"):
        EvoWorld.from_json(str(bad))
    world = EvoWorld.from_json(str(WORLDS / "Walker-v0.json"))
    world.add_from_array("robot", np.array([[3, 3], [4, 4]]), 1, 1)
    with pytest.raises(ValueError, match="overlaps with an existing object"):
        world.add_from_array("other", np.array([[3]]), 1, 1)
    sim = EvoSim(world)
    with pytest.raises(ValueError, match="nope is not a valid object name"):
        sim.object_pos_at_time(0, "nope")
    with pytest.raises(ValueError, match="expected action with 4 values but got action with 3"):
        sim.set_action("robot", np.ones(3))
    with pytest.raises(ValueError, match="ground is not a valid robot name"):
        sim.set_action("ground", np.ones(4))
    with pytest.raises(ValueError, match=r"time 5 is outside valid range \[0, 0\]"):
        sim.pos_at_time(5)
    with pytest.raises(ValueError, match="mode movie is not a valid mode"):
        EvoViewer(sim).render("movie")


def test_screen_rendering_without_a_display_says_how_to_render_to_an_array(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    world = EvoWorld.from_json(str(WORLDS / "Walker-v0.json"))
    world.add_from_array("robot", np.array([[3, 3], [4, 4]]), 1, 1)
    with pytest.raises(RuntimeError, match=r"no display to open a window on; render to an RGB "
                       r"array instead \(.*render\('img'\)"):  # fmt: skip
        EvoViewer(EvoSim(world)).render("screen")
    env = gym.make("voxelgym/Walker-v0", body=np.full((3, 3), 3), render_mode="human")
    env.reset(seed=0)
    with pytest.raises(RuntimeError, match="no display to open a window on"):
        env.step(np.ones(9))
    img = gym.make("voxelgym/Walker-v0", body=np.full((3, 3), 3), render_mode="img")
    img.reset(seed=0)
    assert img.render().shape == (320, 640, 3)  # EvoGym's mode name: an RGB array


def test_world_objects_move_and_print(capsys):
    world = EvoWorld()
    world.add_from_array("box", np.array([[1, 1], [1, 1]]), 2, 0)
    world.move_object("box", 4, 1)
    assert world.objects["box"].get_pos() == (4, 1)
    assert world.grid_size.x == 6
    obj = world.remove_object("box")
    assert isinstance(obj, WorldObject)
    world.add_object(obj)
    world.pretty_print()
    assert "R R" in capsys.readouterr().out


def test_sample_robot_validates_its_shape_and_distribution():
    """EvoGym's sample_robot loops forever on (0, 0) and fails deep inside on (5,): here
    both, a non-integer side and a negative or non-finite distribution are one ValueError."""
    import numpy as np
    import pytest

    from voxelgym.evogym import sample_robot

    for shape in [(0, 0), (5,), (5, 5.0), (3, -1), "5x5"]:
        with pytest.raises(ValueError, match="robot_shape must be two positive integers"):
            sample_robot(shape)
    for pd in ([0.5, -0.1, 0.2, 0.2, 0.2], [0.6, 0.1, np.nan, 0.1, 0.1]):
        with pytest.raises(ValueError, match="finite and non-negative"):
            sample_robot((5, 5), np.array(pd))
    structure, _connections = sample_robot((3, 4))
    assert structure.shape == (3, 4)


def test_plain_ids_have_evogym_s_float64_spaces_and_observations():
    import gymnasium as gym

    import voxelgym.evogym.envs  # noqa: F401

    body = np.full((5, 5), 3)
    plain = gym.make("Carrier-v0", body=body)
    ours = gym.make("voxelgym/Carrier-v0", body=body)
    assert plain.observation_space.dtype == plain.action_space.dtype == np.float64
    assert ours.observation_space.dtype == ours.action_space.dtype == np.float32
    first, _ = plain.reset(seed=0)
    mine, _ = ours.reset(seed=0)
    assert first.dtype == np.float64
    assert mine.dtype == np.float32
    np.testing.assert_array_equal(first.astype(np.float32), mine)
    action = np.full(plain.action_space.shape, 1.2)
    stepped = plain.step(action)[0]
    assert plain.observation_space.contains(stepped)
    np.testing.assert_array_equal(stepped.astype(np.float32), ours.step(action)[0])
    with pytest.raises(ValueError, match="dtype must be float32 or float64"):
        gym.make("voxelgym/Carrier-v0", body=body, dtype=np.int32)


def _sight_slice(task, kind, points: int) -> tuple[int, object]:
    """Where the task's first ``kind`` sight piece sits in its observation."""
    offset = 0
    for piece in task.observation:
        if type(piece) is kind:
            return offset, piece
        offset += piece.size({"robot": points})
    return -1, None


SIGHTED = [t.id for t in ts.TASKS.values() if not t.objects and not t.layout and any(
    isinstance(p, ts.FloorSight | ts.CeilingSight) for p in t.observation)]  # fmt: skip


@pytest.mark.parametrize("task_id", SIGHTED)
def test_the_numpy_sight_rule_is_the_kernel_s_twin(task_id):
    """BenchmarkBase.get_floor_obs / get_ceil_obs (EvoGym's numpy rule, restated) against the
    kernel's FloorSight / CeilingSight on the same world, body and actions, bit for bit in
    float64: random bodies, every step of a random-action rollout, and at reset, where grid-
    aligned terrain sits exactly on the column edges (ties)."""
    from voxelgym._tasks import WORLDS
    from voxelgym.evogym import sample_robot

    task = ts.task(task_id)
    rng = np.random.default_rng(7)
    compared = ties = 0
    for seed in range(4):
        np.random.seed(seed)  # noqa: NPY002 (sample_robot draws from numpy's global RNG)
        body, connections = sample_robot((5, 5))
        if seed == 0:  # a full block: its COM sits on a column edge at reset
            body, connections = np.full((5, 5), 3), None
        try:
            env = gym.make(f"voxelgym/{task_id}", body=body, connections=connections,
                           dtype=np.float64).unwrapped  # fmt: skip
        except ValueError:
            continue  # a body that does not fit this task's start
        world = EvoWorld.from_json(str(WORLDS / task.world))
        world.add_from_array("robot", body, *task.robot_at, connections=connections)
        twin = BenchmarkBase(world)
        obs, _ = env.reset(seed=0)
        twin.reset()
        points = twin.object_pos_at_time(0, "robot").shape[1]
        for step in range(30):
            if step:
                action = rng.uniform(0.6, 1.6, env.action_space.shape)
                obs = env.step(action)[0]
                twin.sim.set_action("robot", action)
                twin.sim.step()
            for kind, rule in ((ts.FloorSight, twin.get_floor_obs),
                               (ts.CeilingSight, twin.get_ceil_obs)):  # fmt: skip
                offset, piece = _sight_slice(task, kind, points)
                if piece is None:
                    continue
                theirs = rule("robot", list(piece.terrain), piece.reach, piece.sight_range)
                np.testing.assert_array_equal(obs[offset : offset + 2 * piece.reach + 1], theirs)
                compared += 1
                if step == 0:
                    com_x = twin.sim.object_pos_at_time(0, "robot")[0].mean()  # as the rule
                    terrain_x = np.concatenate([twin.sim.object_pos_at_time(0, t)[0]
                                                for t in piece.terrain])  # fmt: skip
                    edges = com_x + np.arange(-piece.reach, piece.reach + 2) - 0.5
                    ties += int(np.isin(terrain_x, edges).any())
    assert compared >= 30
    assert ties > 0  # the reset put terrain points exactly on a column's edge


def test_evogym_s_observation_helpers_give_the_task_s_observation():
    """BenchmarkBase's get_vel_com_obs and get_relative_pos_obs (EvoGym's tutorial reads its
    observation from them) equal Walker-v0's observation (to rounding: EvoGym's helpers go
    through voxel units); they scaled positions twice before (a hundredth of the truth)."""
    from voxelgym._tasks import WORLDS

    task = ts.task("Walker-v0")
    body = np.array([[3, 3, 3, 3, 3], [3, 4, 4, 4, 3], [3, 4, 0, 4, 3]])
    world = EvoWorld.from_json(str(WORLDS / task.world))
    world.add_from_array("robot", body, *task.robot_at)
    twin = BenchmarkBase(world)
    twin.reset()
    env = gym.make("voxelgym/Walker-v0", body=body, dtype=np.float64).unwrapped
    obs, _ = env.reset(seed=0)
    rng = np.random.default_rng(3)
    for _ in range(40):
        action = rng.uniform(0.6, 1.6, env.action_space.shape)
        obs = env.step(action)[0]
        twin.sim.set_action("robot", action)
        twin.sim.step()
        helpers = np.concatenate((twin.get_vel_com_obs("robot"),
                                  twin.get_relative_pos_obs("robot")))  # fmt: skip
        np.testing.assert_allclose(helpers, obs, rtol=0, atol=1e-12)
    com = twin.get_pos_com_obs("robot")
    np.testing.assert_allclose(com, env.simulator.com(0, "robot"), rtol=0, atol=1e-12)


@pytest.mark.parametrize("case", SIM["env_methods"], ids=lambda c: c["task"])
def test_a_plain_id_env_s_evogym_methods_give_evogym_s_numbers(case):
    """EvoGymBase's methods on ``gym.make(task).unwrapped``, against EvoGym 2.0.0's own env at
    reset (the orientation to the bit) and after 20 steps."""
    import voxelgym.evogym.envs  # noqa: F401  (registers the plain ids)

    env = gym.make(case["task"], body=np.array(case["body"])).unwrapped
    env.reset(seed=0)
    np.testing.assert_array_equal(env.get_actuator_indices("robot"), case["indices"])
    assert env.get_dim_action_space("robot") == case["dims"]
    n = env.action_space.shape[0]
    for t in range(21):
        want = case["at"].get(str(t))
        if want is not None:
            assert env.get_time() == env.sim.get_time() == want["time"] == want["sim_time"]
            for name, ours in (
                ("robot_pos", env.object_pos_at_time(env.get_time(), "robot")),
                ("vel_com", env.get_vel_com_obs("robot")),
                ("pos_com", env.get_pos_com_obs("robot")),
                ("relative", env.get_relative_pos_obs("robot")),
            ):
                np.testing.assert_allclose(ours, want[name], rtol=0, atol=1e-9, err_msg=name)
            if t == 0:
                assert env.get_ort_obs("robot").tolist() == want["ort"]  # to the bit
            else:
                np.testing.assert_allclose(env.get_ort_obs("robot"), want["ort"], atol=1e-9)
        if t < 20:
            env.step(actions(t, n))


def test_a_plain_id_env_offers_evogym_base_s_methods_in_its_units():
    """``gym.make("Walker-v0").unwrapped`` has EvoGymBase's methods in BenchmarkBase's units
    and ``.sim`` is an EvoSim of the env's own simulation: equal to a BenchmarkBase twin of
    the same world stepped with the same actions, and to the env's own observation."""
    import voxelgym.evogym.envs  # noqa: F401  (registers the plain ids)
    from voxelgym._tasks import WORLDS as TASK_WORLDS

    body = np.array([[3, 3, 3, 3, 3], [3, 4, 4, 4, 3], [3, 4, 0, 4, 3]])
    env = gym.make("BridgeWalker-v0", body=body).unwrapped
    assert isinstance(env.sim, EvoSim)
    assert isinstance(env.default_viewer, EvoViewer)
    task = ts.task("BridgeWalker-v0")
    world = EvoWorld.from_json(str(TASK_WORLDS / task.world))
    world.add_from_array("robot", body, *task.robot_at)
    twin = BenchmarkBase(world)
    obs, _ = env.reset(seed=0)
    twin.reset()
    assert env.get_time() == twin.get_time() == 0
    np.testing.assert_array_equal(env.get_actuator_indices("robot"),
                                  twin.get_actuator_indices("robot"))  # fmt: skip
    assert env.get_dim_action_space("robot") == env.action_space.shape[0]
    rng = np.random.default_rng(5)
    for t in range(1, 31):
        action = rng.uniform(0.6, 1.6, env.action_space.shape)
        obs = env.step(action)[0]
        twin.step({"robot": action})
        assert env.get_time() == twin.get_time() == t
        for name in sorted(env.sim._object_names & twin.sim._object_names):
            np.testing.assert_array_equal(env.object_pos_at_time(t, name),
                                          twin.object_pos_at_time(t, name))  # fmt: skip
            np.testing.assert_array_equal(env.object_vel_at_time(t, name),
                                          twin.object_vel_at_time(t, name))  # fmt: skip
        assert env.object_orientation_at_time(t, "robot") == obs[2]  # the observed heading
        helpers = np.concatenate((env.get_vel_com_obs("robot"), env.get_ort_obs("robot"),
                                  env.get_relative_pos_obs("robot")))  # fmt: skip
        np.testing.assert_allclose(helpers, obs, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(env.pos_at_time(10), twin.pos_at_time(10))  # history kept
    assert env.render() is None
    assert len(env.sim._object_names & twin.sim._object_names) >= 2  # terrain compared too
    env.reset(seed=1)
    assert env.get_time() == 0
    frame = gym.make("Walker-v0", body=body, render_mode="rgb_array").unwrapped
    frame.reset(seed=0)
    assert frame.default_viewer.render("img").shape == (600, 1200, 3)


@pytest.mark.parametrize("task_id", sorted(ts.TASKS))
def test_every_task_is_evogym_s_class_in_evogym_s_module(task_id):
    import importlib

    import voxelgym
    import voxelgym.evogym.envs as envs

    task = ts.task(task_id)
    module, name = task.evogym_class.split(":")
    cls = getattr(importlib.import_module(module.replace("evogym", "voxelgym.evogym", 1)), name)
    assert cls.__name__ == name
    assert getattr(envs, name) is cls  # re-exported by evogym.envs, as EvoGym's are
    assert issubclass(cls, voxelgym.ENV_CLASSES[task_id])
    body = np.array([[3, 3, 3], [3, 3, 3], [3, 0, 3]])
    try:
        env = cls(body=body, render_mode="rgb_array")
    except ValueError:
        pytest.skip(f"{task_id}: this body does not fit its start")
    assert env.observation_space.dtype == env.action_space.dtype == np.float64
    env.reset(seed=0)
    assert env.render().shape == (600, 1200, 3)
    made = gym.make(task_id, body=body)
    assert type(made.unwrapped) is cls
