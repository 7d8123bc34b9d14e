"""Offline multi-objective UAV path planner (no flight dynamics here)."""
