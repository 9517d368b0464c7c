"""gfvsi tools: bag analysis, controller presets and the in-process loop, loop margins, the main job."""
