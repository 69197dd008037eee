"""Learned policies for warehouse-ops."""
