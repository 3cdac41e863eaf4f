"""Gymnasium env, SAC training, policies and evaluation."""
