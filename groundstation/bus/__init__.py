"""The zenoh bus: sessions, key expressions and versioned payloads."""
