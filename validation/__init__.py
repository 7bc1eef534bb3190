"""Reference cases with known answers: exact fractal sets and profiles, contact-mechanics references."""
