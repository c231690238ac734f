"""What the simulator's results become: files written whole or not at all, tables, summaries, figures."""
