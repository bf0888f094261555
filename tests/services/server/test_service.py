"""build_server_core: the server's logic from its settings, its coordinator warmed before any robot waits."""

from __future__ import annotations

from services.server import service
from services.server.settings import ServerSettings


def test_the_server_core_warms_its_coordinator(monkeypatch):
    warmed = []
    made = service.make_coordinator

    def make(name, overrides=None):
        coordinator = made(name, overrides)
        coordinator.warm_up = lambda: warmed.append(coordinator.name)
        return coordinator

    monkeypatch.setattr(service, "make_coordinator", make)
    for name in ("routing", "voronoi"):
        core = service.build_server_core(ServerSettings(coordinator=name, input_workers=0))
        assert core.coordinator.name == name
    assert warmed == ["routing", "voronoi"]


def test_the_server_takes_its_viewpoint_search_and_algorithm_1_from_the_robots_strategy():
    from shared.strategies.oens import OensSettings
    from shared.strategies.tour import TourSettings

    tour = TourSettings(min_gain_voxels=80)
    clusters, viewpoints = service.strategy_server_parts(tour)
    assert clusters is None and viewpoints == tour.viewpoints()
    core = service.build_server_core(ServerSettings(coordinator="routing", input_workers=0), None, viewpoints)
    assert core.cfg.merged_planning.viewpoints.min_gain_voxels == 80
    oens = OensSettings(unknown_fraction=0.7)
    clusters, viewpoints = service.strategy_server_parts(oens)
    assert viewpoints is None and clusters.unknown_fraction == 0.7
    default = service.build_server_core(ServerSettings(coordinator="routing", input_workers=0))
    assert default.cfg.merged_planning.viewpoints != tour.viewpoints()  # no strategy: the defaults


def test_the_server_process_reads_the_strategy_and_its_keys_from_its_settings():
    from services.server.main import server_parts

    assert server_parts(ServerSettings()) == ()
    settings = ServerSettings(strategy="tour", strategy_settings={"min_gain_voxels": "90"})
    clusters, viewpoints = server_parts(settings)
    assert clusters is None and viewpoints.min_gain_voxels == 90


def test_up_gives_the_server_the_strategy_and_its_keys():
    from services.launcher.main import UpConfig, child_commands
    from services.strategy_settings import StrategyOverrides

    overrides = StrategyOverrides({"min_gain_voxels": 90}, {"max_viewpoints": 30})
    cfg = UpConfig(world="office", robots=2, strategy="tour", coordinator="routing", overrides=overrides)
    server = dict(child_commands(cfg, "tcp/127.0.0.1:7447"))["server"]
    assert server[server.index("--strategy") + 1] == "tour"
    sets = [server[i + 1] for i, a in enumerate(server) if a == "--strategy-set"]
    assert sets == ["min_gain_voxels=90", "coordinator.max_viewpoints=30"]
    robot = dict(child_commands(cfg, "tcp/127.0.0.1:7447"))["r1"]
    assert "coordinator.max_viewpoints=30" not in robot


def test_octofleet_server_s_flags_give_it_the_strategy_and_its_keys(monkeypatch):
    import services.server.main as server_main
    from services.cli import build_parser

    seen = []
    monkeypatch.setattr(server_main, "main", lambda config: seen.append(config.settings) or 0)
    args = build_parser().parse_args(
        ["server", "--fleet", "t", "--coordinator", "routing", "--strategy", "tour",
         "--strategy-set", "min_gain_voxels=80", "--strategy-set", "coordinator.max_viewpoints=30"]
    )
    assert args.func(args) == 0
    (settings,) = seen
    assert settings.strategy == "tour" and settings.strategy_settings == {"min_gain_voxels": "80"}
    assert settings.coordinator_settings == {"max_viewpoints": "30"}
    assert server_main.server_parts(settings)[1].min_gain_voxels == 80
