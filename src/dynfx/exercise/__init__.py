"""dynfx.exercise: the networked battlefield (orchestrator, hosts, report) — the main job."""
