# expect: not valid YAML
# a YAML tag that would run code under yaml.load: safe_load refuses it, nothing is executed
/**:
  ros__parameters:
    speed: !!python/object/apply:os.system ["touch /tmp/vbi_pwned"]
