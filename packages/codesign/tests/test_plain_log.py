"""The plain log of a study: runs report from threads of one process, and each line reaches
the stream whole, in one write (print's separate newline let two runs' lines run together)."""

import threading

from codesign.progress import PlainReporter


class Writes:
    """A stream that keeps every write call, yielding between calls to invite interleaving."""

    def __init__(self) -> None:
        self.calls: list[str] = []

    def write(self, text: str) -> None:
        self.calls.append(text)
        threading.Event().wait(0.0005)

    def flush(self) -> None:
        pass


def test_lines_from_many_threads_arrive_whole():
    stream = Writes()
    reporters = [PlainReporter(stream) for _ in range(4)]

    def talk(n: int) -> None:
        for k in range(50):
            reporters[n].message(f"run {n}: line {k}")

    threads = [threading.Thread(target=talk, args=(n,)) for n in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(stream.calls) == 200
    assert all(c.endswith("\n") and c.count("\n") == 1 and "] run " in c for c in stream.calls)
    assert {c.split("] ", 1)[1] for c in stream.calls} == {
        f"run {n}: line {k}\n" for n in range(4) for k in range(50)
    }
