"""Reward terms learned from object positions: POEL's purpose models and ALAN*'s environment change."""
