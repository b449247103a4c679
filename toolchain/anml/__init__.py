"""The ANML-with-hierarchy language: grammar, reader and writer."""
