"""Training of the built-in YOLOv8-style detector in plain PyTorch (the `train` dependency group).

Nothing here is imported by the service: it needs torch, which the service image never carries.
"""
