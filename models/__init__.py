"""The book's equations, parameters and MJCF models (z down in the book, z up in MuJoCo)."""
