"""Screen Space Obscurances."""
