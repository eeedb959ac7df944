"""Cai & Chen reproduced: the paper's studies (Figs. 3-9), its numbers, its claims checked by
stated rules (verdicts), the readings of its Table 1 (variants), the figures' data tables and
the report of ``maglevsim reproduce``."""
