"""Time integration and solves of du/dt = A u + b."""
