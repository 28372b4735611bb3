# A collision object of the planning scene, modelled on moveit_msgs/CollisionObject (ROS 2): the same field names,
# types and operations for the part vistamp uses. Left out: type (object_recognition_msgs/ObjectType), planes +
# plane_poses (unbounded solids), subframe_names + subframe_poses (vistamp plans for a ball, not a frame).
# The planner node also accepts moveit_msgs/msg/CollisionObject itself where MoveIt's interfaces are installed.

# A header, used for interpreting the poses (any frame TF connects to the planning frame)
std_msgs/Header header

# The object's pose relative to the header
geometry_msgs/Pose pose

# The id of the object
string id

# The collision geometries associated with the object.
# Their poses are with respect to the object's pose

# Solid geometric primitives (BOX, SPHERE, CYLINDER; CONE and PRISM are refused)
shape_msgs/SolidPrimitive[] primitives
geometry_msgs/Pose[] primitive_poses

# Meshes (closed triangle meshes)
shape_msgs/Mesh[] meshes
geometry_msgs/Pose[] mesh_poses

# Adds the object to the planning scene. If the object previously existed, it is replaced.
byte ADD=0

# Removes the object from the environment entirely (everything that matches the specified id; an empty id: all)
byte REMOVE=1

# Append to an object that already exists in the planning scene. If the object does not exist, it is added.
byte APPEND=2

# If an object already exists in the scene, new poses can be sent (the geometry arrays must be left empty)
# if solely moving the object is desired
byte MOVE=3

# Operation to be performed
byte operation
