"""A cell in containers: its compose file, the healthcheck, and secure mode's provisioning."""
