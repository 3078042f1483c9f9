"""LASeR's chat-model calls, recorded in the run store so that a run is auditable and its
resume exact: a call already stored is answered from the store (the model is not asked
again), a new one is asked and stored before its answer is used. The API key stays in the
environment (``OPENAI_API_KEY``); the store holds the URL, the model, prompts and answers."""

from __future__ import annotations

import json

from codesign.errors import StoreError


class RecordedChat:
    """The ``chat(messages, params)`` LASeR's search calls, over a run store and a client."""

    def __init__(self, store, client, generation_of) -> None:
        """``store``: the run's :class:`~codesign.store.RunStore` (its ``llm_call`` and
        ``add_llm_call``); ``client``: a :class:`morph_laser.ChatClient`."""
        self.store, self.client = store, client
        self.generation_of = generation_of  # () -> the generation whose offspring are asked
        self.calls = 0  # calls made by this run so far (replayed ones included)

    def __call__(self, messages: list[dict], params: dict) -> str:
        from morph_laser import ChatError

        number = self.calls
        self.calls += 1
        stored = self.store.llm_call(number)
        if stored is not None:
            same = json.dumps(stored["messages"]) == json.dumps(messages) and json.dumps(
                stored["params"], sort_keys=True
            ) == json.dumps(params, sort_keys=True)
            if not same:
                raise StoreError(
                    f"chat call {number} of {self.store.folder} replays with another prompt "
                    "than was stored: the folder was written by another version or config"
                )
            if stored["error"] is not None:
                raise ChatError(stored["error"])
            return stored["answer"]
        try:
            answer = self.client.complete(messages, **params)
        except ChatError as exc:
            self.store.add_llm_call(number, self.generation_of(), messages, params, None, str(exc))
            raise
        self.store.add_llm_call(number, self.generation_of(), messages, params, answer, None)
        return answer
