"""gfvsi tools: scenario runner, bag recorder, bag analysis and benchmarks."""
