"""A minimal client of the OpenAI chat-completions protocol (stdlib only).

Any compatible server works: vLLM, llama.cpp's server, Ollama, a hosted API. ``base_url`` is
what the openai client calls its base URL (e.g. ``http://localhost:8000/v1``); requests go to
``{base_url}/chat/completions``. The API key comes from the environment (``OPENAI_API_KEY``, as
the openai client reads it) and is sent only in the ``Authorization`` header: it never
appears in an error message, a log or a return value. Transient failures (connection errors,
timeouts, HTTP 429 and 5xx) are retried with exponential backoff; other HTTP errors are not.
"""

from __future__ import annotations

import json
import os
import time
import urllib.error
import urllib.request
from dataclasses import dataclass

API_KEY_ENV = "OPENAI_API_KEY"


class ChatError(RuntimeError):
    """The chat endpoint failed (the message is one line and holds no secret)."""


@dataclass(frozen=True)
class ChatClient:
    """Chat completions from ``base_url`` with ``model``."""

    base_url: str
    model: str
    timeout: float = 60.0
    """Seconds to wait for one answer."""
    retries: int = 3
    """Tries after the first for a transient failure."""
    backoff: float = 1.0
    """Seconds before the first retry; doubled for each next one."""

    def _headers(self) -> dict[str, str]:
        headers = {"Content-Type": "application/json"}
        key = os.environ.get(API_KEY_ENV)
        if key:
            headers["Authorization"] = f"Bearer {key}"
        return headers

    def _url(self, path: str) -> str:
        return self.base_url.rstrip("/") + path

    def check(self) -> None:
        """Raise :class:`ChatError` with one line if nothing answers at ``base_url`` (any
        HTTP answer, even 404 from a server without ``/models``, counts as reachable)."""
        request = urllib.request.Request(self._url("/models"), headers=self._headers())
        try:
            with urllib.request.urlopen(request, timeout=min(self.timeout, 10.0)):
                return
        except urllib.error.HTTPError as exc:
            if exc.code in (401, 403):
                raise ChatError(
                    f"the chat endpoint {self.base_url} refused the credentials (HTTP "
                    f"{exc.code}); set {API_KEY_ENV}"
                ) from None
            return
        except (urllib.error.URLError, OSError, ValueError) as exc:
            reason = getattr(exc, "reason", exc)
            raise ChatError(
                f"no chat endpoint answers at {self.base_url} ({reason}); start the model "
                "server or check --llm-url"
            ) from None

    def complete(self, messages: list[dict], **params) -> str:
        """The first choice's message content for ``messages`` with sampling ``params``
        (temperature, top_p, presence_penalty, max_tokens)."""
        body = json.dumps({"model": self.model, "messages": messages, **params}).encode()
        delay, last = self.backoff, "no attempt"
        for attempt in range(self.retries + 1):
            if attempt:
                time.sleep(delay)
                delay *= 2
            request = urllib.request.Request(
                self._url("/chat/completions"), data=body, headers=self._headers()
            )
            try:
                with urllib.request.urlopen(request, timeout=self.timeout) as response:
                    data = json.loads(response.read().decode())
            except urllib.error.HTTPError as exc:
                last = f"HTTP {exc.code}"
                if exc.code == 429 or exc.code >= 500:
                    continue
                raise ChatError(f"the chat endpoint answered {last} ({exc.reason})") from None
            except TimeoutError:
                last = f"no answer within {self.timeout:g} s"
                continue
            except (urllib.error.URLError, OSError) as exc:
                last = f"connection failed ({getattr(exc, 'reason', exc)})"
                continue
            except ValueError:
                raise ChatError("the chat endpoint answered something that is not JSON") from None
            try:
                content = data["choices"][0]["message"]["content"]
            except (KeyError, IndexError, TypeError):
                raise ChatError("the chat endpoint's answer has no choices[0].message") from None
            return content if isinstance(content, str) else ""
        raise ChatError(f"the chat endpoint failed {self.retries + 1} times; last: {last}")
