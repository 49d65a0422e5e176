//! Orbits (§1.3): Keplerian elements from the dissertation's inputs, Kepler's equation, and TLE orbits via SGP4.
