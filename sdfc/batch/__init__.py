"""Manifests of many renders and the runner that draws them."""
