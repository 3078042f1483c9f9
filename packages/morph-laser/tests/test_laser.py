"""LASeR: parsing designs out of text, the chat client against a real local HTTP server
(errors, timeouts, retries, secrets), and the search's proposals, reflection and limits."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import morph_evolve as me
import morph_laser as ml
from morph_laser import prompts
from morph_laser.testing import ChatServer

GRID = np.array([[0, 3, 3, 0, 0], [1, 2, 2, 1, 0], [4, 4, 4, 4, 4], [1, 0, 0, 1, 0],
                 [1, 0, 0, 1, 0]])  # fmt: skip


def styles(grid: np.ndarray) -> list[str]:
    nested = str(grid.tolist())
    return [
        f"<begin>{nested}<end>",
        f"Here it is:\n<begin>\nnp.array({nested})\n<end>\nGood luck.",
        f"<begin>\n{np.array2string(grid)}\n<end>",  # numpy's own print, no commas
        f"```python\nnp.array({nested})\n```",  # no markers at all
        "\n".join(" ".join(map(str, row)) for row in grid),  # bare rows
        f"First idea <begin>[[1,1,1,1,1]]<end>, better: <begin>{nested}<end>",
    ]


@given(st.lists(st.integers(0, 4), min_size=25, max_size=25))
def test_any_grid_in_any_usual_format_parses_back(cells):
    grid = np.array(cells).reshape(5, 5)
    for text in styles(grid):
        parsed = ml.parse_grid(text)
        assert parsed is not None, text
        assert np.array_equal(parsed, grid), text


@pytest.mark.parametrize(
    "text",
    ["", "I cannot design robots.", "<begin>[[1, 2, 3]]<end>", "<begin>[[5,5,5,5,5]]*5<end>",
     "<begin>" + str([[7] * 5] * 5) + "<end>", None],
)  # fmt: skip
def test_unreadable_answers_are_none(text):
    assert ml.parse_grid(text) is None


def client(server, **kw):
    return ml.ChatClient(server.url, "scripted", **{"timeout": 2.0, "backoff": 0.01, **kw})


def test_the_client_speaks_chat_completions_and_sends_the_key_only_in_the_header(monkeypatch):
    monkeypatch.setenv("OPENAI_API_KEY", "sk-test-secret")
    with ChatServer([("answer", "hello")]) as server:
        chat = client(server)
        chat.check()
        out = chat.complete([{"role": "user", "content": "hi"}], temperature=1.5, top_p=0.8)
        (request,) = server.requests
    assert out == "hello"
    assert request["path"] == "/v1/chat/completions"
    assert request["body"]["model"] == "scripted"
    assert request["body"]["temperature"] == 1.5
    assert request["body"]["messages"] == [{"role": "user", "content": "hi"}]
    assert request["headers"]["Authorization"] == "Bearer sk-test-secret"


def test_transient_failures_are_retried_with_backoff_and_others_are_not(monkeypatch):
    monkeypatch.setenv("OPENAI_API_KEY", "sk-test-secret")
    script = [("status", 500), ("status", 429), ("slow", 3.0, "late"), ("answer", "finally")]
    with ChatServer(script) as server:
        assert client(server, retries=3).complete([]) == "finally"
        assert len(server.requests) == 4
    with (
        ChatServer([("status", 503)] * 3) as server,
        pytest.raises(ml.ChatError, match="failed 3 times; last: HTTP 503") as info,
    ):
        client(server, retries=2).complete([])
    assert "sk-test-secret" not in str(info.value)
    with ChatServer([("status", 400), ("answer", "never asked")]) as server:
        with pytest.raises(ml.ChatError, match="HTTP 400"):
            client(server).complete([])
        assert len(server.requests) == 1  # a client error is not retried
    with ChatServer([("garbage",)]) as server, pytest.raises(ml.ChatError, match="not JSON"):
        client(server).complete([])


def test_an_unreachable_endpoint_is_one_clear_line():
    with ChatServer() as server:
        url = server.url
    chat = ml.ChatClient(url, "m", timeout=1.0, retries=1, backoff=0.01)
    with pytest.raises(ml.ChatError, match="no chat endpoint answers at") as info:
        chat.check()
    assert "\n" not in str(info.value)
    with pytest.raises(ml.ChatError, match="failed 2 times; last: connection failed"):
        chat.complete([])


def scripted(answers):
    """A chat function answering from a list, recording what it was asked."""
    asked = []

    def chat(messages, params):
        asked.append((messages, params))
        if not answers:
            raise ml.ChatError("script exhausted")
        return answers.pop(0)

    chat.asked = asked
    return chat


GA = me.GAConfig(population_size=6, max_evaluations=30)


def run(search):
    while not search.done:
        new = search.ask()
        search.tell([float((m.body == 1).sum()) for m in new])
    return search


def fresh_designs(n, seed=0):
    rng = np.random.default_rng(seed)
    out, seen = [], set()
    while len(out) < n:
        body = me.sample_body((5, 5), rng)
        if me.body_hash(body) not in seen:
            seen.add(me.body_hash(body))
            out.append(body)
    return out


def test_offspring_come_from_mutation_first_then_from_the_model_with_every_failure_counted():
    designs = fresh_designs(40, seed=9)
    invalid = "<begin>" + str([[1, 0, 0, 0, 1]] + [[0] * 5] * 3 + [[3, 0, 0, 0, 0]]) + "<end>"
    answers = ["I think a snake would do.", invalid]
    answers += [f"<begin>{d.tolist()}<end>" for d in designs]
    chat = scripted(answers)
    laser = ml.LaserConfig("Walker-v0", warmup_generations=1, reflect_probability=0.0)
    search = run(ml.LaserSearch(GA, laser, chat, seed=3))
    first = [m for m in search.history.values() if m.generation == 1]
    assert first
    assert all(m.parent_id is not None for m in first)  # warm-up: mutants
    log = search.logs[0]
    assert log.generation == 2
    assert (log.unparsable, log.invalid) == (1, 1)
    assert log.from_model > 0
    from_model = [m for m in search.history.values() if m.generation >= 2 and m.parent_id is None]
    assert len(from_model) == sum(lg.from_model for lg in search.logs)
    hashes = [m.hash for m in search.history.values()]
    assert len(hashes) == len(set(hashes)) == GA.max_evaluations
    messages, params = chat.asked[0]
    assert messages[0]["role"] == "system"
    assert "<begin>" in messages[1]["content"]
    assert params["temperature"] == 1.5
    assert params["presence_penalty"] == 1.1


def test_repeats_and_the_call_limit_hand_over_to_mutation():
    designs = fresh_designs(1, seed=4)
    chat = scripted([f"<begin>{designs[0].tolist()}<end>"] * 50)
    laser = ml.LaserConfig("Carrier-v0", warmup_generations=0, calls_per_generation=7,
                           reflect_probability=0.0)  # fmt: skip
    search = run(ml.LaserSearch(GA, laser, chat, seed=1))
    for log in search.logs:
        assert log.calls <= 7
    assert search.logs[0].from_model == 1  # the first answer is new, the rest are repeats
    assert search.logs[0].repeats == 6
    assert search.logs[0].from_mutation > 0


def test_a_too_similar_proposal_is_sent_back_for_a_small_change():
    search = ml.LaserSearch(GA, ml.LaserConfig("Walker-v0", warmup_generations=0,
                            reflect_probability=1.0), scripted([]), seed=2)  # fmt: skip
    search.ask()
    near = search.members[0].body.copy()
    swap = {1: 2, 2: 1, 3: 4, 4: 3}
    r, c = np.argwhere(near > 0)[0]
    near[r, c] = swap[int(near[r, c])]  # same shape and actuators: valid, 24 voxels shared
    assert me.is_valid_body(near)
    revised = fresh_designs(1, seed=11)[0]
    search.chat = scripted([f"<begin>{near.tolist()}<end>", "change the corner",
                            f"<begin>{revised.tolist()}<end>"])  # fmt: skip
    search.tell([float(i) for i in range(len(search.members))])
    log = search.logs[0]
    assert log.too_similar == 1
    assert log.reflected == 1
    assert any(np.array_equal(m.body, revised) for m in search.members)
    talk, params = search.chat.asked[1]
    assert talk[-1]["content"] == prompts.REFLECT
    assert search.chat.asked[2][0][-1]["content"] == prompts.REFLECT_ANSWER
    assert params["temperature"] == 0.7


def test_the_same_answers_give_the_same_run():
    designs = fresh_designs(60, seed=5)
    answers = [f"<begin>{d.tolist()}<end>" for d in designs]
    laser = ml.LaserConfig("Pusher-v0", warmup_generations=1)
    a = run(ml.LaserSearch(GA, laser, scripted(list(answers)), seed=8))
    b = run(ml.LaserSearch(GA, laser, scripted(list(answers)), seed=8))
    assert [m.hash for m in a.history.values()] == [m.hash for m in b.history.values()]


def test_the_search_against_a_real_server():
    designs = fresh_designs(60, seed=6)
    script = [("status", 500), ("answer", "no grid here"), ("slow", 1.5, "too late")]
    script += [("answer", f"<begin>{d.tolist()}<end>") for d in designs]
    with ChatServer(script) as server:
        chat_client = ml.ChatClient(server.url, "scripted", timeout=1.0, retries=2,
                                    backoff=0.01)  # fmt: skip

        def chat(messages, params):
            return chat_client.complete(messages, **params)

        laser = ml.LaserConfig("Walker-v0", warmup_generations=1)
        search = run(ml.LaserSearch(GA, laser, chat, seed=4))
    assert sum(log.from_model for log in search.logs) > 0
    assert search.logs[0].unparsable >= 1
    assert len({m.hash for m in search.history.values()}) == GA.max_evaluations


def test_prompts_name_the_task_and_list_designs_in_ascending_fitness():
    shots = [(GRID, 2.0), (GRID * 0 + 1, -1.0), (np.full((5, 5), 3), 0.5)]
    text = ml.user_prompt("Carrier-v0", shots, target=2.4)
    assert "carry it to the right" in text
    assert text.index("-1.000") < text.index("0.500") < text.index("2.000")
    assert "fitness of 2.400" in text
    with pytest.raises(ValueError, match="no LASeR prompt"):
        ml.user_prompt("Jumper-v0", shots, 1.0)


def test_any_task_takes_its_words_from_task_text():
    shots = [(np.full((5, 5), 3), 1.0)]
    text = ml.user_prompt("Jumper-v0", shots, 1.5, task_text="The task: jump up high.")
    assert "The task: jump up high. A design is valid" in text
    config = ml.LaserConfig("Jumper-v0", task_text="The task: jump up high. ")
    assert config.task_text.startswith("The task")
    with pytest.raises(ValueError, match="pass task_text"):
        ml.LaserConfig("Jumper-v0")


def test_prompts_name_the_bodies_shape_and_keep_the_published_text_for_5x5():
    shots = [(np.full((3, 3), 4), 1.0)]
    assert ml.prompts.system_prompt() == ml.prompts.SYSTEM
    assert ml.prompts.user_prompt("Walker-v0", shots, 1.5, shape=(5, 5)) == ml.user_prompt(
        "Walker-v0", shots, 1.5
    )
    small = ml.prompts.user_prompt("Walker-v0", shots, 1.5, shape=(3, 4))
    assert "a 3 x 4 grid" in small
    assert "5 x 5" not in small.split("A design is valid")[0]
    assert "a 3 x 4 matrix" in ml.prompts.system_prompt((3, 4))
