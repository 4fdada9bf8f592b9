"""The compute pool: fair slots, bounded concurrency, cancellation within one chunk."""

from __future__ import annotations

import threading
import time

from app.testing import wait_for
from app.workers import POOL, FairGate, Runner, gated


def test_slots_go_to_waiters_in_arrival_order_without_barging():
    gate = FairGate(1)
    order, holder_again = [], threading.Event()
    release = threading.Event()

    def holder():
        with gate.slot():
            release.wait()
        holder_again.set()
        with gate.slot():  # asks again at once: must queue behind the waiters
            order.append("holder")

    def waiter(name):
        with gate.slot():
            order.append(name)

    threads = [threading.Thread(target=holder)]
    threads[0].start()
    assert wait_for(lambda: gate.busy == 1)
    for name in "abc":
        threads.append(threading.Thread(target=waiter, args=(name,)))
        threads[-1].start()
        queued = len(threads) - 1
        assert wait_for(lambda: gate.waiting == queued)  # noqa: B023 (called right here)
    release.set()
    for t in threads:
        t.join(5)
    assert order == ["a", "b", "c", "holder"]
    assert gate.busy == 0 and gate.waiting == 0


def test_a_first_chunk_goes_before_later_chunks_already_waiting():
    gate = FairGate(1)
    order, release = [], threading.Event()

    def holder():
        with gate.slot():
            release.wait()

    def waiter(name, first):
        with gate.slot(first):
            order.append(name)

    threads = [threading.Thread(target=holder)]
    threads[0].start()
    assert wait_for(lambda: gate.busy == 1)
    for name, first in (("later-a", False), ("later-b", False), ("first-c", True),
                        ("first-d", True)):
        threads.append(threading.Thread(target=waiter, args=(name, first)))
        threads[-1].start()
        queued = len(threads) - 1
        assert wait_for(lambda: gate.waiting == queued)  # noqa: B023 (called right here)
    release.set()
    for t in threads:
        t.join(5)
    assert order == ["first-c", "first-d", "later-a", "later-b"]  # each kind in arrival order
    assert gate.busy == 0 and gate.waiting == 0


def test_no_more_kernels_run_at_once_than_slots():
    gate, inside, peak, lock = FairGate(2), [0], [0], threading.Lock()

    def chunks():
        for _ in range(5):
            with lock:
                inside[0] += 1
                peak[0] = max(peak[0], inside[0])
            time.sleep(0.005)
            with lock:
                inside[0] -= 1
            yield 1

    jobs = [POOL.submit(lambda: sum(gated(chunks(), lambda: True, gate))) for _ in range(8)]
    assert [j.result(10) for j in jobs] == [5] * 8
    assert peak[0] == 2  # 8 jobs, 2 slots: never more, and the slots were used


def test_a_new_job_supersedes_the_old_within_one_chunk():
    runner, seen = Runner(), []

    def job(alive, gen):
        for k in runner.gated(iter(range(1000)), alive):
            seen.append((gen, k))
            time.sleep(0.01)

    runner.submit(job)
    assert wait_for(lambda: len(seen) >= 3)
    runner.submit(job)
    assert wait_for(lambda: any(g == 2 for g, _ in seen))
    old = [k for g, k in seen if g == 1]
    time.sleep(0.1)
    assert [k for g, k in seen if g == 1] == old
    runner.close()
    assert wait_for(lambda: runner.active == 0)
