import os

# Installed third-party plugins must not leak into the test run.
os.environ.setdefault("SPHFV_PLUGINS", "")
