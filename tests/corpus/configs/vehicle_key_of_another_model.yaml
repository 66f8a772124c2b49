# expect: unknown parameter(s) vehicle.sensors for vehicle.model 'half_car' (models: 'half_car', 'half_car_axles'); allowed: body_mass, c1, c2, d1, d2, front_axle_load, k1, k2, model, pitch_inertia, preset, rear_axle_load, wheelbase
# the 4-DOF model's key on the default half-car: the allowed keys include those taken before the model is built
/**:
  ros__parameters:
    vehicle:
      sensors: axle
      front_axle_load: 60000.0
      rear_axle_load: 110000.0
