"""Shared runtime for every bridgeinspect service: server bootstrap, storage, events, operations."""
