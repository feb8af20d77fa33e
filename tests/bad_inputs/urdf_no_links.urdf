<robot name="r">
</robot>
