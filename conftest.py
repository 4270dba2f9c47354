"""Root conftest: every test session gets a real MinIO server and Zenoh router on demand."""

pytest_plugins = ["bridgeinspect.core.testing"]
