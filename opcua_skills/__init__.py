"""opcua-skills: skill-based production modules over OPC UA, composed by behavior trees."""

__version__ = "0.1.0"
