"""Stability: of a periodic steady state (the unit-to-unit map, its monodromy and Floquet
verdict) and of EMS levitation (the linearised loop, growth rates of histories)."""
