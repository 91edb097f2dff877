# simhuman::io — file formats and asset production: text scanning with located
# errors, VRML97 / H-Anim, the joint hierarchy file, postures, body generation.
simhuman_library(NAME io DEPS simhuman::components)
