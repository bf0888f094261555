"""--charge-compute (services/runner/compute_charge.py): a step's output takes effect its wall time later,
and its service is busy until then; with a fake stopwatch, so the test is exact."""

from __future__ import annotations

from services.runner.compute_charge import ChargedService


class FakeBus:
    def __init__(self) -> None:
        self.sent: list[tuple[str, bytes]] = []

    def put(self, key: str, payload: bytes) -> None:
        self.sent.append((key, payload))


class FakeClock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


class SlowService:
    """Puts one message per step; each step takes ``cost_s`` of the fake wall clock."""

    def __init__(self, bus: FakeBus, clock: FakeClock, cost_s: float) -> None:
        self.bus, self.clock, self.cost_s = bus, clock, cost_s
        self.steps: list[float] = []

    def step(self, now_s: float) -> None:
        self.steps.append(now_s)
        self.bus.put("cmd", f"{now_s:.2f}".encode())
        self.clock.t += self.cost_s


def _charged(cost_s: float) -> tuple[ChargedService, SlowService, FakeBus]:
    bus, clock = FakeBus(), FakeClock()
    svc = SlowService(bus, clock, cost_s)
    return ChargedService("r1", svc, bus, stopwatch=clock), svc, bus


def test_output_is_delayed_by_the_step_wall_time_and_the_service_is_busy_meanwhile():
    charged, svc, bus = _charged(cost_s=0.25)
    for i in range(11):  # sim ticks every 0.1 s
        charged.step(round(i * 0.1, 6))
    # Steps at 0.0 (busy to 0.25), 0.3 (to 0.55), 0.6 (to 0.85), 0.9 (to 1.15).
    assert svc.steps == [0.0, 0.3, 0.6, 0.9]
    # Each step's output went out at the first tick at or after its end: 0.3, 0.6, 0.9 (the last is held).
    assert [p for _, p in bus.sent] == [b"0.00", b"0.30", b"0.60"]
    assert charged.summary() == {"charged_s": 1.0, "max_step_s": 0.25, "steps": 4}


def test_a_step_that_takes_no_time_delivers_at_once_and_is_never_busy():
    charged, svc, bus = _charged(cost_s=0.0)
    for i in range(5):
        charged.step(i * 0.1)
    assert len(svc.steps) == 5
    assert [p for _, p in bus.sent] == [b"0.00", b"0.10", b"0.20", b"0.30", b"0.40"]


def test_puts_outside_a_step_go_out_at_once():
    charged, _svc, bus = _charged(cost_s=1.0)
    bus.put("alive", b"x")  # the service's bus.put is the charge's hold now; outside a step: immediate
    assert bus.sent == [("alive", b"x")]
