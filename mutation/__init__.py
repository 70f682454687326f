"""Mutation testing of the algorithm modules (`make mutate`, docs/testing.md); not part of the hab package."""
